//! The level rule along a plan file of either dimension, for both checkers
//! ([`super::workspace`], [`super::coords`]): the stretches of its segments, the true start's level, the problems
//! at the joints, the largest start level `ℓ₀` the rule accepts (where the closed-loop runs
//! start) and the level bound at any plan time (what a run is held to).

use crate::plan::{Plan, PlanError};
use crate::switching::{track_levels, LevelReport, LevelStretch};
use funnel_core::{FunnelEvaluator, System};

/// Bisection steps for the start level `ℓ₀`.
const START_LEVEL_STEPS: usize = 40;

/// The level rule's view of `plan`: one stretch per segment, with each generator's
/// between-samples margins `chords[g]` (one per reference state).
pub(crate) fn stretches<'a, S>(
    plan: &'a Plan<S>,
    evaluators: &'a [FunnelEvaluator],
    chords: &'a [Vec<f64>],
) -> Vec<LevelStretch<'a>> {
    plan.segments
        .iter()
        .map(|s| LevelStretch {
            generator: &plan.generators[s.generator],
            evaluator: &evaluators[s.generator],
            clock0: s.clock0,
            dt: s.dt,
            states: &s.states,
            inputs: &s.inputs,
            between: &chords[s.generator],
        })
        .collect()
}

/// The true start's level `V̂/β` in the first funnel (above 1: outside it).
pub(crate) fn start_level<S>(
    plan: &Plan<S>,
    system: &System,
    evaluators: &[FunnelEvaluator],
) -> Result<f64, PlanError> {
    let first = &plan.segments[0];
    let ev = &evaluators[first.generator];
    let mut e0 = vec![0.0; system.n_states()];
    system.error(&plan.start, &first.states[0], &mut e0);
    Ok(ev.value(first.clock0, &e0, &first.states[0]).map_err(|e| PlanError::Evaluation(e.to_string()))? / ev.beta())
}

/// The level rule from the true start's level: a problem for every joint that fails, and the
/// report.
pub(crate) fn check_joints(
    stretches: &[LevelStretch],
    start_level: f64,
    problems: &mut Vec<String>,
) -> Result<LevelReport, PlanError> {
    let levels = track_levels(stretches, start_level.min(1.0)).map_err(|e| PlanError::Evaluation(e.to_string()))?;
    for j in levels.joints.iter().filter(|j| !j.passes) {
        problems.push(format!(
            "joint {}: the old funnel's level bound {:.4} needs level {:.4} of the new one (inclusion ratio {:.3}): the switch is not sound",
            j.stretch + 1,
            j.level_before,
            j.level_after,
            j.inclusion_ratio
        ));
    }
    if start_level > 1.0 {
        problems.push("the true start is not inside the first funnel".into());
    }
    Ok(levels)
}

/// `ℓ₀`: the largest start level with which the level rule passes at every joint, by bisection
/// (the rule is monotone in it); 1 when it passes from the whole first funnel, the true start's
/// level when even that fails.
pub(crate) fn largest_start_level(stretches: &[LevelStretch], start_level: f64) -> f64 {
    let passes = |l: f64| track_levels(stretches, l).is_ok_and(|r| r.passes());
    let l = start_level.min(1.0);
    if passes(1.0) {
        1.0
    } else if !passes(l) {
        l
    } else {
        largest_level(l, 1.0, START_LEVEL_STEPS, passes)
    }
}

/// The largest level in `[ok, bad]` that `holds`, by `steps` bisections, for a `holds` that is
/// monotone (true below some level, false above) with `holds(ok)` true.
pub(crate) fn largest_level(mut ok: f64, mut bad: f64, steps: usize, holds: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..steps {
        let mid = 0.5 * (ok + bad);
        if holds(mid) {
            ok = mid;
        } else {
            bad = mid;
        }
    }
    ok
}

/// The level bound at plan time `t` in segment `seg`: the larger of the bounds at the samples
/// around it (the bound holds at samples; between them the level can be at most the larger,
/// since the bound of the later sample covers the whole step).
pub(crate) fn bound_at<S>(plan: &Plan<S>, levels: &LevelReport, seg: usize, t: f64) -> f64 {
    let s = &plan.segments[seg];
    let l = &levels.levels[seg];
    let x = ((t - s.t0) / s.dt).max(0.0);
    let k = (x.floor() as usize).min(l.len() - 1);
    let k1 = (k + 1).min(l.len() - 1);
    if x == x.floor() {
        l[k]
    } else {
        l[k].max(l[k1])
    }
}
