//! Re-checking a plan from its file alone, and simulating the true system along it.
//!
//! [`check_plan`] trusts nothing the planner computed. From the plan file it re-derives:
//!
//! * **the reference**: every step re-integrated from `states[k]` under `inputs[k]` with fine
//!   RK4 of the reference model (16 sub-steps), within [`REFERENCE_TOLERANCE`] of
//!   `states[k+1]`;
//! * **admissibility**: every state and input, at every sub-step, inside its generator's region
//!   at its clock (and the clock inside a time-varying generator's horizon);
//! * **the funnel against the scene** at four sub-samples per step, each cross-section grown by
//!   its own swept margin (see [`crate::validity`]) and tested against the workspace and the
//!   obstacles present within half a sub-step;
//! * **switching**: the level rule ([`crate::switching::track_levels`]) at every joint where the
//!   generator changes, with the reference model's between-samples margins
//!   ([`crate::model::ReferenceModel::chord_margins`]) for the shells' boxes;
//! * **the goal**: the final cross-section inside the goal region; **the start**: the true
//!   start inside the first funnel.
//!
//! Then it simulates the **true** system (exact dynamics, inputs clipped to their limits) in
//! closed loop with each segment's `K̂`, from the true start and from states on and inside the
//! boundary of `{V̂ ≤ ℓ₀β}` of the first funnel (`ℓ₀` the largest start level the level rule
//! accepts: 1, the whole funnel, unless a joint needs less), under random disturbance
//! schedules, and counts runs whose level `V̂/β` exceeds the rule's level bound (1 where no
//! shell applies: leaving the funnel), whose true position meets an obstacle present at the
//! time or leaves the workspace, or that end outside the goal.

use crate::check_levels;
use crate::collision::Ellipse;
use crate::goal::GoalRegion;
use crate::model::ReferenceModel;
use crate::plan::{Plan, PlanError};
use crate::scene::Shape;
use crate::section::FunnelSection;
use crate::switching::LevelReport;
use crate::validity::{substep_validity, Validity, ValidityChecker};
use funnel_core::simulate::{rk4_step, ReferenceOde, Workspace};
use funnel_core::{FunnelEvaluator, FunnelGenerator, System};

/// Largest difference allowed between a stored reference state and the re-integrated one.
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

/// Options of [`check_plan`].
#[derive(Clone, Debug, PartialEq)]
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
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self { trials: 200, seed: 1, dt: 2e-3, keep_runs: 0, threads: 0, cancel: None }
    }
}

/// What [`check_plan`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CheckReport {
    /// Largest difference between a stored and a re-integrated reference state.
    pub reference_error: f64,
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
    /// ([`crate::switching::track_levels`]; the bound is 1 where no shell applies, so this is
    /// `V̂/β` itself for a plan without shells).
    pub max_level: f64,
    /// The level `ℓ₀` of the first funnel the runs start on and inside (the largest the level
    /// rule accepts), for a scene in state coordinates always and otherwise when it is below 1;
    /// `None`: the runs start on and inside the whole first funnel.
    pub start_level: Option<f64>,
    /// Positions of the kept runs, `(plan time, [x, y])`.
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

/// Everything derived once from the plan's generators.
struct Derived {
    system: System,
    sections: Vec<FunnelSection>,
    evaluators: Vec<FunnelEvaluator>,
    /// Per generator, the reference's between-samples margins at its segments' step.
    chords: Vec<Vec<f64>>,
    /// The reference model, for motion bounds between samples (the same the planners use;
    /// `None` when the system's reference cannot be planned with, and the rates at both ends
    /// of each sub-step bound the motion instead).
    model: Option<Box<dyn ReferenceModel>>,
    /// The position states of the plane.
    plane: [usize; 2],
    /// The heading state, if the system has one.
    heading: Option<usize>,
    validity: ValidityChecker,
    goal: GoalRegion,
}

/// Re-checks `plan` and simulates the true system along it.
pub fn check_plan(plan: &Plan, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
    let start = std::time::Instant::now();
    plan.validate()?;
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        return Err(PlanError(format!("simulation step dt = {} must be positive and finite", opts.dt)));
    }
    let system = plan.system()?;
    if plan.start.len() != system.n_states() {
        return Err(PlanError(format!(
            "start has {} entries, the system `{}` {} states",
            plan.start.len(),
            system.name,
            system.n_states()
        )));
    }
    if let Some(coord) = crate::check_coords::time_and_state(plan, &system)? {
        check_limits(plan, opts)?;
        return crate::check_coords::check_coords(plan, &system, coord, opts);
    }
    let (system, sections) = system_and_sections(plan)?;
    let model = crate::model::for_generators(&system, &plan.generators).ok();
    let chords = (0..plan.generators.len())
        .map(|gi| {
            let dt = plan.segments.iter().filter(|s| s.generator == gi).map(|s| s.dt).fold(0.0, f64::max);
            match &model {
                Some(m) => m.chord_margins(gi, dt),
                None => vec![f64::INFINITY; system.reference.states.len()],
            }
        })
        .collect();
    let plane = system.position_plane();
    let d = Derived {
        evaluators: sections.iter().map(|s| s.evaluator().clone()).collect(),
        chords,
        model,
        plane,
        heading: system.frame().and_then(|f| f.heading).map(|h| h.state),
        validity: ValidityChecker::new(&plan.scene),
        goal: GoalRegion::new(plan.scene.goal.clone()),
        system,
        sections,
    };
    check_limits(plan, opts)?;
    let mut report = CheckReport::default();
    for (i, sec) in d.sections.iter().enumerate() {
        if !sec.bounded_between_samples() && plan.segments.iter().any(|s| s.generator == i) {
            report.problems.push(format!(
                "generator {i} (`{}`): its funnel's shape depends on the reference or is not affine in t, so the test between samples cannot bound it",
                plan.generators[i].name
            ));
        }
    }
    check_reference(plan, &d, &mut report);
    check_endpoints(plan, &d, &mut report);
    let stretches = check_levels::stretches(plan, &d.evaluators, &d.chords);
    let start_level = check_levels::start_level(plan, &d.system, &d.evaluators)?;
    check_levels::check_joints(&stretches, start_level, &mut report.problems)?;
    if opts.trials > 0 {
        let l0 = check_levels::largest_start_level(&stretches, start_level);
        if l0 < 1.0 {
            report.start_level = Some(l0);
        }
        let bound = crate::switching::track_levels(&stretches, l0).map_err(|e| PlanError(e.to_string()))?;
        simulate(plan, &d, &bound, l0, opts, &mut report)?;
    }
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The limits on the closed-loop runs' work, checked before any run.
fn check_limits(plan: &Plan, opts: &CheckOptions) -> Result<(), PlanError> {
    if opts.trials > 0 {
        // The simulated time is the sum of the steps, whatever the `duration` field says.
        let simulated: f64 = plan.segments.iter().map(|s| s.dt * s.steps() as f64).sum();
        let run_steps = simulated.max(plan.duration) / opts.dt;
        if run_steps.is_nan() || run_steps > MAX_RUN_STEPS {
            return Err(PlanError(format!(
                "the plan lasts {} s: one closed-loop run at dt = {} s would take {run_steps:.3e} steps, more than the limit MAX_RUN_STEPS = {MAX_RUN_STEPS:e} (use a larger dt or no trials)",
                plan.duration, opts.dt
            )));
        }
        if run_steps * opts.trials as f64 > MAX_TOTAL_STEPS {
            return Err(PlanError(format!(
                "{} runs of {run_steps:.3e} steps each are more than the limit MAX_TOTAL_STEPS = {MAX_TOTAL_STEPS:e}; use fewer trials",
                opts.trials
            )));
        }
    }
    Ok(())
}

/// The system of the plan's generators (all the same system, checked) and each generator's
/// cross-section.
fn system_and_sections(plan: &Plan) -> Result<(System, Vec<FunnelSection>), PlanError> {
    // The pictures and this checker read the position plane; a scene in state coordinates is
    // checked by `check_coords` and is refused here rather than read as positions.
    if let Some(c) = &plan.scene.coords {
        return Err(PlanError(format!(
            "the scene's obstacles live in the coordinates ({}, {}); the plan pictures read the position plane only, \
             so this plan is not drawn (check-plan checks it)",
            c[0], c[1]
        )));
    }
    let system = plan.system()?;
    let sections = plan
        .generators
        .iter()
        .map(|g| FunnelSection::new(g, &system).map_err(|e| PlanError(e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((system, sections))
}

/// Values of the region's variables, aligned with its bounds, from a reference state and input.
pub(crate) fn region_point(g: &FunnelGenerator, xr: &[f64], ur: &[f64], out: &mut Vec<f64>) {
    out.clear();
    for b in g.region.bounds() {
        let v = g
            .ref_state_vars
            .iter()
            .position(|n| *n == b.name)
            .map(|k| xr[k])
            .or_else(|| g.ref_input_vars.iter().position(|n| *n == b.name).map(|k| ur[k]))
            .unwrap_or(f64::NAN);
        out.push(v);
    }
}

/// Whether the reference state `y` with the held input `u` is admissible for `g` at `clock`
/// (clamped to a time-varying generator's horizon), with a relative slack of `1e-9` for the
/// rounding of the re-integration; `pt` is scratch.
pub(crate) fn admissible(g: &FunnelGenerator, y: &[f64], u: &[f64], clock: f64, pt: &mut Vec<f64>) -> bool {
    region_point(g, y, u, pt);
    let tol = 1e-9 * (1.0 + pt.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    g.region.contains(clock.min(g.horizon.unwrap_or(f64::INFINITY)), pt, tol)
}

/// Compares the re-integrated end `y` of step `j` of segment `k` with the stored state:
/// records the difference in `reference_error` and, past [`REFERENCE_TOLERANCE`], the problem.
/// True when it is past.
pub(crate) fn reference_mismatch(report: &mut CheckReport, k: usize, j: usize, y: &[f64], stored: &[f64]) -> bool {
    let err = y.iter().zip(stored).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    report.reference_error = report.reference_error.max(err);
    if err > REFERENCE_TOLERANCE {
        report.problems.push(format!(
            "segment {k}, step {j}: states[{}] differs from the reference model's solution by {err:.3e} (tolerance {REFERENCE_TOLERANCE:e})",
            j + 1
        ));
    }
    err > REFERENCE_TOLERANCE
}

/// Reference consistency, admissibility and the funnel against the scene, at sub-steps.
fn check_reference(plan: &Plan, d: &Derived, report: &mut CheckReport) {
    const SUB: usize = 16;
    const SCENE_SUB: usize = 4;
    let n = d.system.n_states();
    let mut ws = Workspace::new(n);
    let mut pt = Vec::new();
    let mut checks = 0u64;
    let mut f0 = vec![0.0; n];
    let mut f1 = vec![0.0; n];
    for (k, seg) in plan.segments.iter().enumerate() {
        let g = &plan.generators[seg.generator];
        let section = &d.sections[seg.generator];
        for (j, u) in seg.inputs.iter().enumerate() {
            let h = seg.dt / SUB as f64;
            let mut y = seg.states[j].clone();
            let clock0 = seg.clock0 + seg.dt * j as f64;
            let t0 = seg.t0 + seg.dt * j as f64;
            let mut held = ReferenceOde { system: &d.system, u_r: u.clone() };
            for s in 0..=SUB {
                let clock = clock0 + h * s as f64;
                if !admissible(g, &y, u, clock, &mut pt) {
                    report.problems.push(format!(
                        "segment {k}, step {j}: the reference {y:?} with input {u:?} leaves generator `{}`'s region at clock {clock}",
                        g.name
                    ));
                    return;
                }
                if s % (SUB / SCENE_SUB) == 0 && s < SUB {
                    // The funnel over this quarter step: the cross-section at its start, grown
                    // by the motion over the quarter (bounded by the car model where known,
                    // else by the rates at both ends).
                    let hq = seg.dt / SCENE_SUB as f64;
                    let mut yq = y.clone();
                    rk4_step(&mut held, 0.0, &mut yq, hq, &mut ws);
                    let (speed, turn) = match &d.model {
                        Some(m) => {
                            let b = m.motion_bound(seg.generator, &y, u, hq);
                            (b.speed, b.turn)
                        }
                        None => {
                            d.system.f_ref(&y, u, &mut f0);
                            d.system.f_ref(&yq, u, &mut f1);
                            let [i, j] = d.plane;
                            let sp = f0[i].hypot(f0[j]).max(f1[i].hypot(f1[j]));
                            let tr = d.heading.map_or(0.0, |h| f0[h].abs().max(f1[h].abs()));
                            (sp, tr)
                        }
                    };
                    let t = t0 + h * s as f64;
                    report.scene_samples += 2;
                    let ends = [(clock, y.as_slice()), (clock + hq, yq.as_slice())];
                    let v = substep_validity(section, &d.validity, t, hq, ends, speed, turn, &mut checks);
                    if v != Validity::Free {
                        let what = match v {
                            Validity::Obstacle(i) => format!("meets obstacle {i}"),
                            _ => "is not inside the workspace".into(),
                        };
                        report
                            .problems
                            .push(format!("segment {k}, step {j}: the funnel over t = {t:.4} … {:.4} {what}", t + hq));
                        return;
                    }
                }
                if s < SUB {
                    rk4_step(&mut held, 0.0, &mut y, h, &mut ws);
                }
            }
            if reference_mismatch(report, k, j, &y, &seg.states[j + 1]) {
                return;
            }
        }
    }
}

/// Admissibility at joints and the goal (switching and the start are the level rule's,
/// [`check_levels::check_joints`]).
fn check_endpoints(plan: &Plan, d: &Derived, report: &mut CheckReport) {
    let mut pt = Vec::new();
    for (k, w) in plan.segments.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        if a.generator == b.generator {
            continue;
        }
        let gb = &plan.generators[b.generator];
        region_point(gb, &b.states[0], &b.inputs[0], &mut pt);
        if !gb.region.contains(b.clock0, &pt, 1e-9) {
            report.problems.push(format!(
                "joint {}: the reference is not admissible for generator `{}`",
                k + 1,
                gb.name
            ));
        }
    }
    let last = plan.segments.last().expect("validated: non-empty");
    let xr = last.states.last().expect("validated");
    let clock = last.clock0 + last.dt * last.steps() as f64;
    if !d.sections[last.generator].at(clock, xr).is_some_and(|e| d.goal.reached(&e)) {
        report.problems.push("the final funnel is not inside the goal region".into());
    }
}

/// True if the true position `p` is off every obstacle present at `t` and inside the workspace.
fn position_free(plan: &Plan, p: [f64; 2], t: f64) -> bool {
    Shape::Box(plan.scene.workspace).contains(p)
        && !plan.scene.obstacles.iter().any(|o| o.active_at(t) && o.shape.contains(p))
}

struct RunOutcome {
    escaped: bool,
    collided: bool,
    missed_goal: bool,
    max_level: f64,
    positions: Option<Vec<(f64, [f64; 2])>>,
}

fn simulate(
    plan: &Plan,
    d: &Derived,
    levels: &LevelReport,
    l0: f64,
    opts: &CheckOptions,
    report: &mut CheckReport,
) -> Result<(), PlanError> {
    let runs = crate::check_runs::Runs::new(plan, &d.system, &d.evaluators)?;
    let run = |trial: u64| -> Result<RunOutcome, PlanError> {
        let sys = &d.system;
        let n = sys.n_states();
        // Trial 0 starts at the true start; the others on the boundary of {V̂ ≤ ℓ₀β} of the
        // first funnel or inside it, along a random direction.
        let traj = runs.run(trial, l0, opts)?;
        let mut out = RunOutcome {
            escaped: false,
            collided: false,
            missed_goal: false,
            max_level: 0.0,
            positions: (trial < opts.keep_runs as u64).then(Vec::new),
        };
        let mut e = vec![0.0; n];
        for k in 0..traj.len() {
            let t = traj.times[k];
            let (x, xr) = (traj.state(k), traj.ref_state(k));
            let (seg, clock) = runs.segment_at(t);
            let ev = &d.evaluators[plan.segments[seg].generator];
            sys.error(x, xr, &mut e);
            let level = ev.value(clock, &e, xr).map_err(|er| PlanError(er.to_string()))? / ev.beta();
            let bound = check_levels::bound_at(plan, levels, seg, t).max(1e-12);
            out.max_level = out.max_level.max(level / bound);
            out.escaped |= level > bound + 1e-6;
            let [i, j] = d.plane;
            out.collided |= !position_free(plan, [x[i], x[j]], t);
            if let Some(p) = out.positions.as_mut() {
                if k % 10 == 0 || k + 1 == traj.len() {
                    p.push((t, [x[i], x[j]]));
                }
            }
        }
        let last = traj.state(traj.len() - 1);
        out.missed_goal = !plan.scene.goal.contains([last[d.plane[0]], last[d.plane[1]]]);
        Ok(out)
    };
    let all = run_trials(opts, run)?;
    report.trials = opts.trials;
    for o in all {
        report.funnel_escapes += o.escaped as u64;
        report.collisions += o.collided as u64;
        report.goal_misses += o.missed_goal as u64;
        report.max_level = report.max_level.max(o.max_level);
        if let Some(p) = o.positions {
            report.runs.push(p);
        }
    }
    Ok(())
}

/// Runs `run(trial)` for every trial `0..opts.trials` on `opts.threads` workers (0: all
/// cores), stopping before the next run when the cancel flag is raised; the outcomes in trial
/// order. Both checkers' closed-loop runs go through it.
pub(crate) fn run_trials<T: Send>(
    opts: &CheckOptions,
    run: impl Fn(u64) -> Result<T, PlanError> + Sync,
) -> Result<Vec<T>, PlanError> {
    let threads = match opts.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .max(1);
    let outcomes: Vec<Result<Vec<(u64, T)>, PlanError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads as u64)
            .map(|w| {
                let run = &run;
                s.spawn(move || {
                    (w..opts.trials)
                        .step_by(threads)
                        .map(|i| {
                            if opts.cancel.as_ref().is_some_and(funnel_core::CancelFlag::is_cancelled) {
                                return Err(PlanError("the check was interrupted".into()));
                            }
                            run(i).map(|o| (i, o))
                        })
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(PlanError("a simulation worker panicked".into()))))
            .collect()
    });
    let mut all = Vec::new();
    for o in outcomes {
        all.extend(o?);
    }
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().map(|(_, o)| o).collect())
}

/// The funnel cross-sections at every reference sample of a plan, `(plan time, ellipse)`: in
/// the position plane, or for a scene in state coordinates `(t, x_i)` the funnel's interval of
/// `x_i` at each sample as an ellipse of semi-axes `(h/2, w)` centred at `(t, x_{r,i} + c)`.
pub fn plan_sections(plan: &Plan) -> Result<Vec<(f64, Ellipse)>, PlanError> {
    if let Some((sections, _)) = crate::check_coords::coords_picture(plan)? {
        return Ok(sections);
    }
    let (_, sections) = system_and_sections(plan)?;
    Ok(plan
        .samples()
        .filter_map(|(t, k, j)| {
            let s = &plan.segments[k];
            sections[s.generator].at(s.clock0 + s.dt * j as f64, &s.states[j]).map(|e| (t, e))
        })
        .collect())
}
