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
