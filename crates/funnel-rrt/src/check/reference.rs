//! The reference's admissibility and consistency, as both checkers test them.

use super::report::{CheckReport, REFERENCE_TOLERANCE};
use funnel_core::FunnelGenerator;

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

/// Compares the re-integrated end `y` of step `j` of segment `k` with the stored state: records
/// the difference in `reference_error` (the largest) and adds it to `reference_drift` (the sum
/// over the plan); names the step where the sum passes [`REFERENCE_TOLERANCE`]. True when it
/// is past.
pub(crate) fn reference_mismatch(report: &mut CheckReport, k: usize, j: usize, y: &[f64], stored: &[f64]) -> bool {
    let err = y.iter().zip(stored).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    report.reference_error = report.reference_error.max(err);
    let before = report.reference_drift;
    // NaN (a non-finite re-integration) counts as past the tolerance.
    report.reference_drift = if err.is_nan() { f64::INFINITY } else { before + err };
    let past = report.reference_drift.is_nan() || report.reference_drift > REFERENCE_TOLERANCE;
    if past && before <= REFERENCE_TOLERANCE {
        report.problems.push(format!(
            "segment {k}, step {j}: the stored reference is not the reference model's solution under the stored inputs: the differences add up to {:.3e} over the plan by states[{}] (this step {err:.3e}), more than the tolerance {REFERENCE_TOLERANCE:e} for the whole plan",
            report.reference_drift,
            j + 1
        ));
    }
    past
}

/// The jumps of the stored reference at the joints between segments (each within the plan
/// file's own `1e-9`), summed: part of the reference's drift.
pub(crate) fn joint_drift<S>(plan: &crate::plan::Plan<S>) -> f64 {
    plan.segments
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].states.last(), w[1].states.first());
            match (a, b) {
                (Some(a), Some(b)) => a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())),
                _ => 0.0,
            }
        })
        .sum()
}
