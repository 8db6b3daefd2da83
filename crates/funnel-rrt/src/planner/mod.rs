//! Planners: the funnel-tree RRT, the shortcutter that straightens its path, and the assembly
//! of a path into a plan file.
//!
//! Every planner works on reference *edges*: from a reference state, phases of held inputs
//! under one generator ([`crate::model::Phase`]). `walk` propagates an edge with the problem's
//! reference model ([`crate::model::ReferenceModel`]), checks that every sample is admissible
//! for the generator, and checks the funnel of every sample against the scene, conservatively in
//! between (see [`crate::validity`]); it is the one place where "this reference is safe" is
//! decided while planning. [`crate::check`] re-decides it from the plan file alone. No planner
//! names a robot: each asks the reference model to propagate, bound and steer.

pub mod assemble;
pub mod entry;
mod lead;
mod node;
pub mod rrt;
pub mod shortcut;
pub mod trajopt;
pub mod waypoints;

use crate::geometry::{CrossSection, Geometry};
use crate::model::Phase;
use crate::problem::{PlanningError, Problem};
use crate::validity::{swept_margin, Validity};

pub use entry::{plan_scene, PlannerKind, SceneOptions, SceneOutcome, ScenePlanner};
pub use rrt::{plan, PlanOutcome, PlannerOptions};

/// How one generator's samples are checked: the largest step, the margin that covers the
/// motion within half a step of a sample, and the cross-section grown by it.
#[derive(Clone, Debug)]
pub(crate) struct SampleRule<G: Geometry> {
    /// Largest step of an edge, seconds: the sample spacing over the top speed.
    pub max_dt: f64,
    /// The generator's cross-section grown to contain `E ⊕ B(δ)`, with the swept margin
    /// `δ = (h/2)(v̄ + r ω̄)` at `h = max_dt`, the top speed (in space, with the climb) and the
    /// top turn rate.
    pub swept: G::Section,
}

impl<G: Geometry> SampleRule<G> {
    /// The rule of generator `g` for samples `spacing` metres apart at the top speed.
    pub(crate) fn new(problem: &Problem<G>, g: usize, spacing: f64) -> Result<Self, PlanningError> {
        let m = problem.model.top_motion(g);
        let speed = G::speed(&m);
        let max_dt = spacing / speed;
        let reach = problem.sections[g].reach().unwrap_or(0.0);
        let delta = swept_margin(max_dt, speed, reach, m.turn);
        let swept = problem.sections[g].grown(delta).ok_or_else(|| PlanningError::Generator {
            index: g,
            name: problem.generators[g].name.clone(),
            message: format!("its cross-section cannot be grown by the swept margin {delta}"),
        })?;
        Ok(Self { max_dt, swept })
    }
}

/// The result of walking an edge.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WalkResult {
    /// Steps whose end sample is valid, from the start (a prefix of the edge).
    pub valid_steps: usize,
    /// The state after the valid steps.
    pub end: Vec<f64>,
    /// Plan time after the valid steps.
    pub end_time: f64,
    /// True if the walk stopped because the funnel at its end lies in the goal.
    pub reached_goal: bool,
    /// Why it stopped early, if it hit something.
    pub blocked: Option<Blocked>,
}

/// Why a walk stopped before the edge's end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Blocked {
    /// A sample's funnel is not free in the scene.
    Scene(Validity),
    /// A sample left the generator's region.
    Inadmissible,
}

/// What [`walk`] needs besides the edge.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WalkSpec<'a, G: Geometry> {
    /// The generator of the edge.
    pub generator: usize,
    /// Its sample rule.
    pub rule: &'a SampleRule<G>,
    /// The start state and plan time.
    pub start: (&'a [f64], f64),
    /// The edge's phases.
    pub phases: &'a [Phase],
    /// Check the start sample too (a change of generator happens there).
    pub check_start: bool,
    /// Stop as soon as a sample's funnel lies in the goal.
    pub stop_at_goal: bool,
}

/// Relative slack of the admissibility test, for the rounding of propagation.
const ADMISSIBLE_TOL: f64 = 1e-9;

/// Propagates an edge and checks every sample: the reference state with its held input must be
/// in the generator's region, and the sample's cross-section grown by the rule's margin must be
/// free of the workspace boundary and of every obstacle present within half a step of it. Stops
/// at the first invalid sample (the valid prefix is returned) or, if asked, at the first sample
/// whose funnel lies in the goal. One allocation (the state) per walk.
pub(crate) fn walk<G: Geometry>(problem: &Problem<G>, spec: &WalkSpec<G>, checks: &mut u64) -> WalkResult {
    let g = spec.generator;
    let section = &problem.sections[g];
    let region = &problem.regions[g];
    let hw = 0.5 * spec.rule.max_dt;
    let (x0, mut t) = spec.start;
    let mut x = x0.to_vec();
    let sample = |x: &[f64], t: f64, checks: &mut u64| -> Validity {
        match spec.rule.swept.at(0.0, x) {
            Some(e) => G::check(&problem.validity, &e, [t - hw, t + hw], checks),
            None => Validity::OutsideWorkspace,
        }
    };
    let mut out = WalkResult { valid_steps: 0, end: x.clone(), end_time: t, reached_goal: false, blocked: None };
    if spec.check_start {
        let first = spec.phases.first().map(|p| p.input.as_slice());
        let v = match first {
            Some(u) if !region.contains(&x, u, 0.0, ADMISSIBLE_TOL) => Some(Blocked::Inadmissible),
            _ => Some(Blocked::Scene(sample(&x, t, checks))).filter(|b| *b != Blocked::Scene(Validity::Free)),
        };
        if v.is_some() {
            out.blocked = v;
            return out;
        }
    }
    for p in spec.phases {
        for _ in 0..p.steps {
            problem.model.propagate(&mut x, &p.input, p.dt);
            t += p.dt;
            let v = if region.contains(&x, &p.input, 0.0, ADMISSIBLE_TOL) {
                Some(Blocked::Scene(sample(&x, t, checks))).filter(|b| *b != Blocked::Scene(Validity::Free))
            } else {
                Some(Blocked::Inadmissible)
            };
            if v.is_some() {
                out.blocked = v;
                return out;
            }
            out.valid_steps += 1;
            out.end.copy_from_slice(&x);
            out.end_time = t;
            if spec.stop_at_goal
                && G::may_hold(&problem.goal, G::position(problem.model.as_ref(), &x))
                && section.at(0.0, &x).is_some_and(|e| G::reached(&problem.goal, &e))
            {
                out.reached_goal = true;
                return out;
            }
        }
    }
    out
}

/// The first `steps` steps of `phases`.
pub fn truncate(phases: &[Phase], mut steps: usize) -> Vec<Phase> {
    let mut out = Vec::new();
    for p in phases {
        if steps == 0 {
            break;
        }
        let k = p.steps.min(steps);
        out.push(Phase { input: p.input.clone(), dt: p.dt, steps: k });
        steps -= k;
    }
    out
}

/// Checks the planner's numeric options.
pub(crate) fn positive(name: &'static str, v: f64) -> Result<(), PlanningError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(PlanningError::Option { name, message: format!("must be positive and finite, got {v}") })
    }
}
