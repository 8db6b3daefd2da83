//! What a plan check is asked ([`CheckOptions`]) and what it found ([`CheckReport`]), and the
//! limits on its work.

use crate::plan::{Plan, PlanError};

/// Largest difference allowed between the stored reference and the reference model's solution
/// under the stored inputs, accumulated over the whole plan ([`CheckReport::reference_drift`]):
/// the sum over every step of the difference between the stored next state and the state
/// re-integrated from the stored one, and over every joint of the jump between segments.
pub const REFERENCE_TOLERANCE: f64 = 1e-6;

/// Most integration steps of one closed-loop run (`duration / dt`): the same memory bound as
/// `funnel verify`'s runs, since a run here keeps its trajectory in the same way. A plan longer
/// than `MAX_RUN_STEPS · dt` (2000 s at the default step) is refused, naming the limit.
pub use funnel_core::verify::MAX_RUN_STEPS;

/// Most integration steps of all closed-loop runs together (`trials · duration / dt`), which
/// bounds the checker's time to minutes; more is refused with the limit named. Lower than
/// [`funnel_core::verify::MAX_TOTAL_STEPS`]: each step here also checks the funnel against the
/// scene.
pub const MAX_TOTAL_STEPS: f64 = 2e9;

/// A check of a generator's proof (funnel-synth's `proof::check_generator`, which this crate
/// cannot call: it needs the SOS formulation): `Err` with why it fails. The command line and
/// the Python package pass it, so that `check-plan` re-proves every generator a plan uses.
pub type ProofCheck = fn(&funnel_core::FunnelGenerator) -> Result<(), String>;

/// Options of [`check_plan`](crate::check_plan) and [`check_spatial_plan`](crate::check_spatial_plan).
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Closed-loop runs of the true system (0: none).
    pub trials: u64,
    /// Seed of the runs' initial states and disturbances.
    pub seed: u64,
    /// RK4 step of the closed-loop simulation, seconds.
    pub dt: f64,
    /// Keep the runs' positions for pictures (at most this many runs).
    pub keep_runs: usize,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Stops the closed-loop runs before the next run when raised (a Ctrl-C from Python); the
    /// check then fails with "interrupted" and reports nothing.
    pub cancel: Option<funnel_core::CancelFlag>,
    /// Re-proves every generator the plan embeds, before anything else (`None`: only the
    /// record is read, [`funnel_core::Certificate::is_certified`]).
    pub proof_check: Option<ProofCheck>,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self { trials: 200, seed: 1, dt: 2e-3, keep_runs: 0, threads: 0, cancel: None, proof_check: None }
    }
}

/// What [`check_plan`](crate::check_plan) or [`check_spatial_plan`](crate::check_spatial_plan)
/// found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CheckReport {
    /// Largest difference between a stored and a re-integrated reference state.
    pub reference_error: f64,
    /// The differences accumulated over the whole plan: every step's difference and every
    /// joint's, summed (the bound [`REFERENCE_TOLERANCE`] holds for this sum, so that a drift
    /// too small to see at any one step cannot add up to a different reference).
    pub reference_drift: f64,
    /// Generators whose proof was re-checked ([`CheckOptions::proof_check`]) and passed.
    pub proofs_checked: usize,
    /// Every problem found in the plan itself (empty: the plan is consistent and safe).
    pub problems: Vec<String>,
    /// Sub-samples whose funnel was tested against the scene.
    pub scene_samples: u64,
    /// Closed-loop runs.
    pub trials: u64,
    /// Runs that left the funnel.
    pub funnel_escapes: u64,
    /// Runs whose true position met an obstacle or left the workspace.
    pub collisions: u64,
    /// Runs that did not end in the goal.
    pub goal_misses: u64,
    /// Largest ratio over all runs and samples of `V̂/β` to the level rule's bound
    /// (`track_levels`; the bound is 1 where no shell applies, so this is
    /// `V̂/β` itself for a plan without shells).
    pub max_level: f64,
    /// The level `ℓ₀` of the first funnel the runs start on and inside (the largest the level
    /// rule accepts), for a scene in state coordinates always and otherwise when it is below 1;
    /// `None`: the runs start on and inside the whole first funnel.
    pub start_level: Option<f64>,
    /// Positions of the kept runs, `(plan time, [x, y])` (in space the horizontal position: the
    /// picture's top view).
    pub runs: Vec<Vec<(f64, [f64; 2])>>,
    /// Wall-clock time, seconds.
    pub seconds: f64,
}

impl CheckReport {
    /// True if the plan is consistent and safe and no run failed.
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && self.funnel_escapes == 0 && self.collisions == 0 && self.goal_misses == 0
    }
}

/// The limits on the closed-loop runs' work, checked before any run.
pub(super) fn check_limits<S>(plan: &Plan<S>, opts: &CheckOptions) -> Result<(), PlanError> {
    if opts.trials > 0 {
        // The simulated time is the sum of the steps, whatever the `duration` field says.
        let simulated: f64 = plan.segments.iter().map(|s| s.dt * s.steps() as f64).sum();
        let run_steps = simulated.max(plan.duration) / opts.dt;
        if run_steps.is_nan() || run_steps > MAX_RUN_STEPS {
            return Err(PlanError::TooMuchWork(format!(
                "the plan lasts {} s: one closed-loop run at dt = {} s would take {run_steps:.3e} steps, more than the limit MAX_RUN_STEPS = {MAX_RUN_STEPS:e} (use a larger dt or no trials)",
                plan.duration, opts.dt
            )));
        }
        if run_steps * opts.trials as f64 > MAX_TOTAL_STEPS {
            return Err(PlanError::TooMuchWork(format!(
                "{} runs of {run_steps:.3e} steps each are more than the limit MAX_TOTAL_STEPS = {MAX_TOTAL_STEPS:e}; use fewer trials",
                opts.trials
            )));
        }
    }
    Ok(())
}
