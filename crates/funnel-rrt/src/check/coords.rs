//! [`crate::check_plan`] for scenes in state coordinates (`coords = ["t", x_i]`, the plans of
//! trajectory optimisation): obstacles and the goal are boxes in `(t, x_i)`.
//!
//! From the plan file alone it re-derives:
//!
//! * **the reference**: every step re-integrated with 16 RK4 sub-steps of the reference model,
//!   within [`crate::check::REFERENCE_TOLERANCE`] of the next stored state; every sub-step's
//!   state and the held input inside the segment's generator's region;
//! * **the funnel against the scene** at every sub-step `t`: the funnel's interval of `x_i`,
//!   `x_{r,i} + [c − w, c + w]` (the projection of `{V̂ ≤ β}`), grown by `(h_s/2)·|ẋ_{r,i}|`
//!   (the larger of the sub-step's two ends, `h_s` the sub-step), inside the workspace's range
//!   and clear of every obstacle present within half a sub-step;
//! * **switching**: the level rule ([`crate::switching::track_levels`]) at every joint, with
//!   the chord margins of the linear reference model ([`crate::model::LinearModel::chord_margins`])
//!   over each generator's region;
//! * **the goal**: the final interval inside the goal's range at a time in its range; **the
//!   start**: the true start inside the first funnel.
//!
//! The closed-loop runs start from errors on and inside the boundary of `{V̂ ≤ ℓ₀β}` of the
//! first generator, `ℓ₀` the largest start level with which the level rule still passes at
//! every joint (found by bisection; 1 when the plan has no joint that needs it). Each run is
//! simulated on the true system with each segment's `K̂`, and counts as an escape when its
//! level `V̂/β` exceeds the rule's level bound at any sample (a stronger test than leaving the
//! funnel), as a collision when its true `(t, x_i)` meets an obstacle or leaves the workspace,
//! and as a goal miss when its final `(t, x_i)` is outside the goal box.

use super::levels as check_levels;
use super::reference::{admissible, reference_mismatch};
use super::report::{CheckOptions, CheckReport};
use crate::collision::Ellipse;
use crate::model::LinearModel;
use crate::plan::{Plan, PlanError};
use crate::reference_box::ReferenceBox;
use crate::scene::{Coord, Shape};
use crate::switching::{track_levels, LevelReport};
use funnel_core::simulate::{rk4_step, ReferenceOde, Workspace};
use funnel_core::{FunnelEvaluator, System};

/// A box `[t0, lo, t1, hi]` with its time window applied.
fn active_box(o: &crate::scene::Obstacle) -> Option<[f64; 4]> {
    let Shape::Box(b) = o.shape else { return None };
    let (mut t0, mut t1) = (b[0], b[2]);
    if let Some(w) = o.time_window {
        t0 = t0.max(w[0]);
        t1 = t1.min(w[1]);
    }
    Some([t0, b[1], t1, b[3]])
}

/// Checks a plan whose scene is in `(t, x_coord)`.
pub(crate) fn check_coords(
    plan: &Plan,
    system: &System,
    coord: usize,
    opts: &CheckOptions,
) -> Result<CheckReport, PlanError> {
    let started = std::time::Instant::now();
    let mut report = CheckReport::default();
    let evaluators: Vec<FunnelEvaluator> = plan
        .generators
        .iter()
        .map(|g| g.evaluator().map_err(|e| PlanError::Evaluation(e.to_string())))
        .collect::<Result<_, _>>()?;
    let mut boxes = Vec::new();
    for (j, o) in plan.scene.obstacles.iter().enumerate() {
        boxes.push(active_box(o).ok_or_else(|| {
            PlanError::Unsupported(format!("obstacle {j}: a scene in state coordinates has boxes only"))
        })?);
    }
    let Shape::Box(goal) = plan.scene.goal else {
        return Err(PlanError::Unsupported("a scene in state coordinates needs a box goal".into()));
    };
    let model = LinearModel::detect(system).map_err(|e| PlanError::Unsupported(format!("the reference model: {e}")))?;
    let ws = plan.scene.workspace;
    // The funnel against the scene: by its geometry (the outer funnel of a V̂ that depends on
    // the reference, as the planner padded it).
    let shapes: Vec<FunnelEvaluator> = plan
        .generators
        .iter()
        .map(|g| crate::section::geometry_evaluator(g).map_err(|e| PlanError::Evaluation(e.to_string())))
        .collect::<Result<_, _>>()?;
    let interval = |ev: &FunnelEvaluator, clock: f64, xr: &[f64]| -> Result<(f64, f64), PlanError> {
        let e = ev.project(clock, xr, &[coord]).map_err(|e| PlanError::Evaluation(e.to_string()))?;
        let w = e.shape[(0, 0)].max(0.0).sqrt();
        Ok((xr[coord] + e.center[0] - w, xr[coord] + e.center[0] + w))
    };

    // The reference, the regions and the funnel against the scene, at sub-steps.
    const SUB: usize = 16;
    let n = system.n_states();
    let mut wsp = Workspace::new(n);
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    let mut pt = Vec::new();
    'segments: for (k, seg) in plan.segments.iter().enumerate() {
        let g = &plan.generators[seg.generator];
        for (j, u) in seg.inputs.iter().enumerate() {
            let hs = seg.dt / SUB as f64;
            let mut y = seg.states[j].clone();
            let mut held = ReferenceOde { system, u_r: u.clone() };
            for s in 0..=SUB {
                let clock = seg.clock0 + seg.dt * j as f64 + hs * s as f64;
                let t = seg.t0 + seg.dt * j as f64 + hs * s as f64;
                if !admissible(g, &y, u, clock, &mut pt) {
                    report.problems.push(format!(
                        "segment {k}, step {j}: the reference {y:?} with input {u:?} leaves generator `{}`'s region",
                        g.name
                    ));
                    break 'segments;
                }
                let next = {
                    let mut q = y.clone();
                    rk4_step(&mut held, 0.0, &mut q, hs, &mut wsp);
                    q
                };
                if s < SUB {
                    system.f_ref(&y, u, &mut f0);
                    system.f_ref(&next, u, &mut f1);
                    let delta = 0.5 * hs * f0[coord].abs().max(f1[coord].abs());
                    let (lo, hi) = interval(&shapes[seg.generator], clock, &y)?;
                    let (lo, hi) = (lo - delta, hi + delta);
                    report.scene_samples += 1;
                    if !(ws[1] <= lo && hi <= ws[3]) || t < ws[0] || t > ws[2] {
                        report
                            .problems
                            .push(format!("segment {k}, step {j}: the funnel at t = {t:.4} leaves the workspace"));
                        break 'segments;
                    }
                    for (bi, b) in boxes.iter().enumerate() {
                        let present = b[0] <= t + 0.5 * hs && t - 0.5 * hs <= b[2];
                        if present && hi >= b[1] && lo <= b[3] {
                            report.problems.push(format!(
                                "segment {k}, step {j}: the funnel [{lo:.4}, {hi:.4}] at t = {t:.4} meets obstacle {bi}"
                            ));
                            break 'segments;
                        }
                    }
                    y = next;
                }
            }
            if reference_mismatch(&mut report, k, j, &y, &seg.states[j + 1]) {
                break 'segments;
            }
        }
    }

    // Switching: the level rule.
    let chords: Vec<Vec<f64>> = plan
        .generators
        .iter()
        .enumerate()
        .map(|(gi, g)| {
            let (lo, hi) = ReferenceBox::of(g, &g.region).stacked();
            let dt = plan.segments.iter().find(|s| s.generator == gi).map_or(0.0, |s| s.dt);
            model.chord_margins(&lo, &hi, dt)
        })
        .collect();
    let stretches = check_levels::stretches(plan, &evaluators, &chords);
    let start_level = check_levels::start_level(plan, system, &evaluators)?;
    check_levels::check_joints(&stretches, start_level, &mut report.problems)?;
    // The goal.
    let last = plan.segments.last().expect("validated: non-empty");
    let xr = last.states.last().expect("validated");
    let (lo, hi) = interval(&shapes[last.generator], last.clock0 + last.dt * last.steps() as f64, xr)?;
    let t_end = last.t0 + last.dt * last.steps() as f64;
    let tol = 1e-9 * (1.0 + t_end.abs());
    if !(goal[0] - tol <= t_end && t_end <= goal[2] + tol && goal[1] <= lo && hi <= goal[3]) {
        report
            .problems
            .push(format!("the final funnel [{lo:.4}, {hi:.4}] at t = {t_end:.4} is not inside the goal {goal:?}"));
    }

    if opts.trials > 0 {
        // ℓ₀: the largest start level the rule accepts.
        let l0 = check_levels::largest_start_level(&stretches, start_level);
        report.start_level = Some(l0);
        let bound = track_levels(&stretches, l0).map_err(|e| PlanError::Evaluation(e.to_string()))?;
        simulate(plan, system, coord, &evaluators, &bound, l0, &boxes, goal, opts, &mut report)?;
    }
    report.seconds = started.elapsed().as_secs_f64();
    Ok(report)
}

/// One closed-loop run: escaped (the level bound), collided, missed the goal, the largest
/// level over the bound, and its `(t, [t, x_i])` points when it is kept for a picture.
type RunOutcome = (bool, bool, bool, f64, Option<Vec<(f64, [f64; 2])>>);

#[allow(clippy::too_many_arguments)]
fn simulate(
    plan: &Plan,
    sys: &System,
    coord: usize,
    evaluators: &[FunnelEvaluator],
    levels: &LevelReport,
    l0: f64,
    boxes: &[[f64; 4]],
    goal: [f64; 4],
    opts: &CheckOptions,
    report: &mut CheckReport,
) -> Result<(), PlanError> {
    let runs = super::runs::Runs::new(plan, sys, evaluators)?;
    let ws = plan.scene.workspace;
    let run = |trial: u64| -> Result<RunOutcome, PlanError> {
        let n = sys.n_states();
        // On and inside {V̂ ≤ ℓ₀β} (a quadratic form's sublevel set is the funnel scaled by √ℓ₀).
        let traj = runs.run(trial, l0, opts)?;
        let (mut escaped, mut collided, mut worst) = (false, false, 0.0f64);
        let mut points = (trial < opts.keep_runs as u64).then(Vec::new);
        let mut e = vec![0.0; n];
        for k in 0..traj.len() {
            let t = traj.times[k];
            let (x, xr) = (traj.state(k), traj.ref_state(k));
            let (seg, clock) = runs.segment_at(t);
            let ev = &evaluators[plan.segments[seg].generator];
            sys.error(x, xr, &mut e);
            let level = ev.value(clock, &e, xr).map_err(|er| PlanError::Evaluation(er.to_string()))? / ev.beta();
            let bound = check_levels::bound_at(plan, levels, seg, t).max(1e-12);
            worst = worst.max(level / bound);
            escaped |= level > bound + 1e-6;
            let y = x[coord];
            collided |=
                !(ws[1] <= y && y <= ws[3]) || boxes.iter().any(|b| b[0] <= t && t <= b[2] && b[1] <= y && y <= b[3]);
            if let Some(p) = points.as_mut() {
                if k % 10 == 0 || k + 1 == traj.len() {
                    p.push((t, [t, y]));
                }
            }
        }
        let last = traj.state(traj.len() - 1);
        // The run ends with the plan (its end time summed from the steps, so within rounding).
        let t_end = traj.times[traj.len() - 1];
        let tol = 1e-9 * (1.0 + t_end.abs());
        let missed =
            !(goal[0] - tol <= t_end && t_end <= goal[2] + tol && goal[1] <= last[coord] && last[coord] <= goal[3]);
        Ok((escaped, collided, missed, worst, points))
    };
    let outcomes = super::trials::run_trials(opts, run)?;
    report.trials = opts.trials;
    for (escaped, collided, missed, worst, points) in outcomes {
        if let Some(p) = points {
            report.runs.push(p);
        }
        report.funnel_escapes += escaped as u64;
        report.collisions += collided as u64;
        report.goal_misses += missed as u64;
        report.max_level = report.max_level.max(worst);
    }
    Ok(())
}

/// The picture of a plan in `(t, x_i)`: at every reference sample, the funnel's interval of
/// `x_i` drawn as an ellipse of semi-axes `(h/2, w)` centred at `(t, x_{r,i} + c)` (so
/// consecutive samples overlap into the tube), and the reference `(t, x_{r,i})`.
#[allow(clippy::type_complexity)]
pub(crate) fn coords_picture(plan: &Plan) -> Result<Option<(Vec<(f64, Ellipse)>, Vec<(f64, [f64; 2])>)>, PlanError> {
    plan.validate()?;
    let system = plan.system()?;
    let Some(coord) = time_and_state(plan, &system)? else { return Ok(None) };
    // Drawn as checked: by the funnel's geometry (`crate::section::geometry_evaluator`).
    let evaluators: Vec<FunnelEvaluator> = plan
        .generators
        .iter()
        .map(|g| crate::section::geometry_evaluator(g).map_err(|e| PlanError::Evaluation(e.to_string())))
        .collect::<Result<_, _>>()?;
    let mut sections = Vec::new();
    let mut reference = Vec::new();
    for (t, k, j) in plan.samples() {
        let s = &plan.segments[k];
        let xr = &s.states[j];
        reference.push((t, [t, xr[coord]]));
        let e = evaluators[s.generator]
            .project(s.clock0 + s.dt * j as f64, xr, &[coord])
            .map_err(|e| PlanError::Evaluation(e.to_string()))?;
        let half = 0.5 * s.dt;
        if let Some(el) =
            Ellipse::new([t, xr[coord] + e.center[0]], [[half * half, 0.0], [0.0, e.shape[(0, 0)].max(0.0)]])
        {
            sections.push((t, el));
        }
    }
    Ok(Some((sections, reference)))
}

/// The coordinate index of a `["t", x_i]` scene, or why the checker cannot read it.
pub(crate) fn time_and_state(plan: &Plan, system: &System) -> Result<Option<usize>, PlanError> {
    match plan.scene.resolve_coords(&system.states)? {
        None => Ok(None),
        Some([Coord::Time, Coord::State(i)]) => Ok(Some(i)),
        Some(c) => Err(PlanError::Unsupported(format!(
            "check-plan reads scenes in coords [\"t\", state] or the position plane; this one has {c:?}"
        ))),
    }
}
