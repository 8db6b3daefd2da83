//! The check of a plan in its workspace, in the plane or in space (one implementation over
//! [`Geometry`]): the reference re-integrated and admissible at sub-steps, the funnel against
//! the scene between samples, the joints, the goal, then the closed-loop runs of the true
//! system (see [`super`]).

use super::levels as check_levels;
use super::reference::{admissible, reference_mismatch, region_point};
use super::report::{check_limits, CheckOptions, CheckReport};
use super::trials::run_trials;
use crate::geometry::{CrossSection, Geometry, Planar};
use crate::model::ReferenceModel;
use crate::plan::{Plan, PlanError};
use crate::section::FunnelSection;
use crate::switching::LevelReport;
use crate::validity::Validity;
use funnel_core::simulate::{rk4_step, ReferenceOde, Workspace};
use funnel_core::{FunnelEvaluator, System};

/// Everything derived once from the plan's generators.
struct Derived<G: Geometry> {
    system: System,
    sections: Vec<G::Section>,
    evaluators: Vec<FunnelEvaluator>,
    /// Per generator, the reference's between-samples margins at its segments' step.
    chords: Vec<Vec<f64>>,
    /// The reference model, for motion bounds between samples (the same the planners use;
    /// `None` when the system's reference cannot be planned with, and the rates at both ends
    /// of each sub-step bound the motion instead).
    model: Option<Box<dyn ReferenceModel>>,
    /// The position states: the plane's two, or space's three.
    position: G::States,
    /// The heading state, if the system has one.
    heading: Option<usize>,
    validity: G::Validity,
    goal: G::Goal,
}

/// Re-checks a plan in its workspace (see the module doc) and simulates the true system along
/// it; `system` is the plan's ([`Plan::system`]), `start` when the check began.
pub(super) fn check<G: Geometry>(
    plan: &Plan<G::Scene>,
    system: System,
    opts: &CheckOptions,
    start: std::time::Instant,
) -> Result<CheckReport, PlanError> {
    let sections = sections::<G>(plan, &system)?;
    let position =
        G::position_states(&system).map_err(|why| PlanError::Unsupported(format!("a plan in {}: {why}", G::NAME)))?;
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
    let d = Derived::<G> {
        evaluators: sections.iter().map(|s| s.evaluator().clone()).collect(),
        chords,
        model,
        position,
        heading: system.frame().and_then(|f| f.heading).map(|h| h.state),
        validity: G::validity(&plan.scene),
        goal: G::goal(&plan.scene),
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
        let bound = crate::switching::track_levels(&stretches, l0).map_err(|e| PlanError::Evaluation(e.to_string()))?;
        simulate(plan, &d, &bound, l0, opts, &mut report)?;
    }
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// Each generator's cross-section for `system` (the plan's, all generators' the same).
fn sections<G: Geometry>(plan: &Plan<G::Scene>, system: &System) -> Result<Vec<G::Section>, PlanError> {
    plan.generators.iter().map(|g| G::section(g, system).map_err(|e| PlanError::Evaluation(e.to_string()))).collect()
}

/// The system of the plan's generators (all the same system, checked) and each generator's
/// cross-section in the plane, for the pictures.
pub(super) fn system_and_sections(plan: &Plan) -> Result<(System, Vec<FunnelSection>), PlanError> {
    // The pictures read the position plane; a scene in state coordinates is drawn by
    // `super::coords` and is refused here rather than read as positions.
    if let Some(c) = &plan.scene.coords {
        return Err(PlanError::Unsupported(format!(
            "the scene's obstacles live in the coordinates ({}, {}); the plan pictures read the position plane only, \
             so this plan is not drawn (check-plan checks it)",
            c[0], c[1]
        )));
    }
    let system = plan.system()?;
    let sections = sections::<Planar>(plan, &system)?;
    Ok((system, sections))
}

/// Reference consistency, admissibility and the funnel against the scene, at sub-steps.
fn check_reference<G: Geometry>(plan: &Plan<G::Scene>, d: &Derived<G>, report: &mut CheckReport) {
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
                    // by the motion over the quarter (bounded by the reference model where
                    // known — its speed in the workspace's dimension, `G::speed` — else by the
                    // rates at both ends).
                    let hq = seg.dt / SCENE_SUB as f64;
                    let mut yq = y.clone();
                    rk4_step(&mut held, 0.0, &mut yq, hq, &mut ws);
                    let (speed, turn) = match &d.model {
                        Some(m) => {
                            let b = m.motion_bound(seg.generator, &y, u, hq);
                            (G::speed(&b), b.turn)
                        }
                        None => {
                            d.system.f_ref(&y, u, &mut f0);
                            d.system.f_ref(&yq, u, &mut f1);
                            let sp = position_rate(&f0, d.position).max(position_rate(&f1, d.position));
                            let tr = d.heading.map_or(0.0, |h| f0[h].abs().max(f1[h].abs()));
                            (sp, tr)
                        }
                    };
                    let t = t0 + h * s as f64;
                    report.scene_samples += 2;
                    let ends = [(clock, y.as_slice()), (clock + hq, yq.as_slice())];
                    let v = G::substep(section, &d.validity, t, hq, ends, speed, turn, &mut checks);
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

/// `|ṗ|`, the norm of the rates `f` of the position states `states` (in the plane
/// `hypot(ẋ, ẏ)`, in space `hypot(hypot(ẋ, ẏ), ż)`: all three position states' rates, so that
/// a climb is bounded too).
fn position_rate(f: &[f64], states: impl AsRef<[usize]>) -> f64 {
    // A state the rates do not reach (never, for a validated system) bounds nothing: ∞.
    states.as_ref().iter().fold(0.0, |r, &i| r.hypot(f.get(i).copied().unwrap_or(f64::INFINITY)))
}

/// Admissibility at joints and the goal (switching and the start are the level rule's,
/// [`check_levels::check_joints`]).
fn check_endpoints<G: Geometry>(plan: &Plan<G::Scene>, d: &Derived<G>, report: &mut CheckReport) {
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
    if !d.sections[last.generator].at(clock, xr).is_some_and(|e| G::reached(&d.goal, &e)) {
        report.problems.push("the final funnel is not inside the goal region".into());
    }
}

struct RunOutcome {
    escaped: bool,
    collided: bool,
    missed_goal: bool,
    max_level: f64,
    /// The kept run's horizontal positions.
    positions: Option<Vec<(f64, [f64; 2])>>,
}

fn simulate<G: Geometry>(
    plan: &Plan<G::Scene>,
    d: &Derived<G>,
    levels: &LevelReport,
    l0: f64,
    opts: &CheckOptions,
    report: &mut CheckReport,
) -> Result<(), PlanError> {
    let runs = super::runs::Runs::new(plan, &d.system, &d.evaluators)?;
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
            let level = ev.value(clock, &e, xr).map_err(|er| PlanError::Evaluation(er.to_string()))? / ev.beta();
            let bound = check_levels::bound_at(plan, levels, seg, t).max(1e-12);
            out.max_level = out.max_level.max(level / bound);
            out.escaped |= level > bound + 1e-6;
            // The true position (a run's state has the system's n states, so it is never short;
            // if it were, the run would count as a collision rather than pass).
            let p = G::point_at(x, d.position);
            out.collided |= !p.is_some_and(|p| G::position_free(&plan.scene, p, t));
            if let (Some(kept), Some(p)) = (out.positions.as_mut(), p) {
                if k % 10 == 0 || k + 1 == traj.len() {
                    kept.push((t, G::plane_of(p)));
                }
            }
        }
        let last = traj.state(traj.len() - 1);
        out.missed_goal = !G::point_at(last, d.position).is_some_and(|p| G::in_goal(&plan.scene, p));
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
