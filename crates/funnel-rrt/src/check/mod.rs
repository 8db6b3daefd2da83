//! Re-checking a plan from its file alone, and simulating the true system along it, in the
//! plane ([`check_plan`]) and in space ([`check_spatial_plan`]; [`check_any_plan`] takes either).
//!
//! The check trusts nothing the planner computed. From the plan file it re-derives:
//!
//! * **the generators**: every one certified by its record, and (with
//!   [`CheckOptions::proof_check`], as `funnel check-plan` and the Python package run it) by
//!   its proof re-checked without a solver — the first obligations the report names;
//! * **the reference**: every step re-integrated from `states[k]` under `inputs[k]` with fine
//!   RK4 of the reference model (16 sub-steps); the differences from `states[k+1]`, and the
//!   jumps at the joints, summed over the whole plan within [`REFERENCE_TOLERANCE`] — a
//!   per-step drift too small to see cannot add up to another reference;
//! * **admissibility**: every state and input, at every sub-step, inside its generator's region
//!   at its clock (and the clock inside a time-varying generator's horizon);
//! * **the funnel against the scene** at four sub-samples per step, each cross-section grown by
//!   its own swept margin `δ = (h/2)(v̄ + r ω̄)` (see [`crate::validity`]) and tested against
//!   the workspace and the obstacles present within half a sub-step;
//! * **switching**: the level rule (`track_levels`) at every joint where the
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
//!
//! **Both dimensions.** The check is one implementation over [`crate::geometry::Geometry`]: everything above
//! holds as written in the plane and in space. What the dimension changes is the geometry
//! only — the position is the plane's two states ([`funnel_core::System::position_plane`]) or
//! the frame's three ([`crate::section3::position_space`]); the cross-section is an ellipse
//! ([`crate::section`]) or an ellipsoid ([`crate::section3`]) tested against a [`crate::scene::Scene`] or a
//! [`crate::scene::SpatialScene`] ([`crate::validity3`] in space); the speed `v̄` of the swept margin is the
//! planar `|ṗ_r|` or the 3D `hypot(|ṗ_xy|, |ż_r|)` ([`crate::model::Motion::speed3`]; without
//! a reference model, the larger at the sub-step's ends of `hypot` over the rates of all the
//! position states); the true position of a run is tested against the plane's or space's
//! shapes, and the goal is a [`crate::scene::Shape`] or a [`crate::scene::Shape3`]. A scene in state coordinates (`coords`,
//! boxes in `(t, x_i)`) exists in the plane only, and [`check_plan`] checks it on its own path.
//! The report's kept runs are the horizontal positions in both.

mod coords;
pub(crate) mod levels;
pub(crate) mod reference;
mod report;
mod runs;
mod trials;
mod workspace;

pub(crate) use coords::coords_picture;
pub(crate) use reference::admissible;
pub use report::{CheckOptions, CheckReport, ProofCheck, MAX_RUN_STEPS, MAX_TOTAL_STEPS, REFERENCE_TOLERANCE};

use crate::collision::Ellipse;
use crate::geometry::{Planar, Spatial};
use crate::plan::{AnyPlan, Plan, PlanError, PlanScene, SpatialPlan};
use funnel_core::System;

/// Re-checks `plan`, a plan in the plane, and simulates the true system along it (a scene in
/// state coordinates too).
pub fn check_plan(plan: &Plan, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
    check_with(plan, opts, |plan, system, start| match coords::time_and_state(plan, system)? {
        Some(coord) => {
            report::check_limits(plan, opts)?;
            coords::check_coords(plan, system, coord, opts)
        }
        None => workspace::check::<Planar>(plan, system.clone(), opts, start),
    })
}

/// Re-checks `plan`, a plan in space, and simulates the true system along it: the same check
/// and the same report as [`check_plan`]'s, with the funnel's ellipsoids against the 3D scene.
pub fn check_spatial_plan(plan: &SpatialPlan, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
    check_with(plan, opts, |plan, system, start| workspace::check::<Spatial>(plan, system.clone(), opts, start))
}

/// Re-checks a plan of either dimension ([`check_plan`] or [`check_spatial_plan`]).
pub fn check_any_plan(plan: &AnyPlan, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
    match plan {
        AnyPlan::Planar(p) => check_plan(p, opts),
        AnyPlan::Spatial(p) => check_spatial_plan(p, opts),
    }
}

/// What every check does around its dimension's `body`: the structure and the options first,
/// the start's length, then `body(plan, system, start time)`, then the generators' obligations
/// (put first in the report) and the reference's jumps at the joints (added to its drift).
fn check_with<S: PlanScene>(
    plan: &Plan<S>,
    opts: &CheckOptions,
    body: impl FnOnce(&Plan<S>, &System, std::time::Instant) -> Result<CheckReport, PlanError>,
) -> Result<CheckReport, PlanError> {
    let start = std::time::Instant::now();
    plan.validate()?;
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        return Err(PlanError::Options(format!("simulation step dt = {} must be positive and finite", opts.dt)));
    }
    let system = plan.system()?;
    if plan.start.len() != system.n_states() {
        return Err(PlanError::Inconsistent {
            segment: None,
            problem: format!(
                "start has {} entries, the system `{}` {} states",
                plan.start.len(),
                system.name,
                system.n_states()
            ),
        });
    }
    let (certificates, proved) = certificates(plan, opts);
    let mut report = body(plan, &system, start)?;
    let joints = reference::joint_drift(plan);
    if joints > 0.0 {
        let before = report.reference_drift;
        report.reference_drift += joints;
        if before <= REFERENCE_TOLERANCE && report.reference_drift > REFERENCE_TOLERANCE {
            report.problems.push(format!(
                "the stored reference jumps by {joints:.3e} in all at the joints between segments: its drift adds up to {:.3e}, more than the tolerance {REFERENCE_TOLERANCE:e} for the whole plan",
                report.reference_drift
            ));
        }
    }
    // The generators' obligations come first: a plan is no better than its funnels.
    report.problems.splice(0..0, certificates);
    report.proofs_checked = proved;
    Ok(report)
}

/// The first obligations of a plan: every generator it embeds certified by its record and, with
/// [`CheckOptions::proof_check`], by its re-checked proof. The problems, and how many proofs
/// passed.
fn certificates<S>(plan: &Plan<S>, opts: &CheckOptions) -> (Vec<String>, usize) {
    let mut problems = Vec::new();
    let mut proved = 0;
    for (i, g) in plan.generators.iter().enumerate() {
        if let Some(check) = opts.proof_check {
            match check(g) {
                Ok(()) => proved += 1,
                Err(why) => {
                    problems.push(format!("generator {i} (`{}`) does not pass `funnel check`: {why}", g.name));
                    continue;
                }
            }
        }
        if !g.certificate.is_certified() {
            problems.push(format!(
                "generator {i} (`{}`) is not certified (its record claims no rigorous, proved and sealed certificate): a plan made with it is uncertified",
                g.name
            ));
        }
    }
    (problems, proved)
}

/// The funnel cross-sections at every reference sample of a plan, `(plan time, ellipse)`: in
/// the position plane, or for a scene in state coordinates `(t, x_i)` the funnel's interval of
/// `x_i` at each sample as an ellipse of semi-axes `(h/2, w)` centred at `(t, x_{r,i} + c)`.
pub fn plan_sections(plan: &Plan) -> Result<Vec<(f64, Ellipse)>, PlanError> {
    if let Some((sections, _)) = coords::coords_picture(plan)? {
        return Ok(sections);
    }
    let (_, sections) = workspace::system_and_sections(plan)?;
    Ok(plan
        .samples()
        .filter_map(|(t, k, j)| {
            let s = &plan.segments[k];
            sections[s.generator].at(s.clock0 + s.dt * j as f64, &s.states[j]).map(|e| (t, e))
        })
        .collect())
}
