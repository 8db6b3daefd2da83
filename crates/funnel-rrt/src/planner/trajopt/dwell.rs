//! Dwell windows: the boxes a schedule's QP keeps the reference in, before each joint, so that
//! the level rule of [`crate::switching`] passes there.
//!
//! At a joint A → B with inclusion ratio `ρ` the old generator's level must be at most
//! `ℓ* = (1 − 2·margin)/ρ²` ([`crate::switching::switch_level_of_ratio`]; a switch with `ρ < 1` needs
//! nothing). A's certified shells with
//! one box (the same `region`) bring the level bound down while the reference stays in that
//! box; two windows are candidates:
//!
//! * the last `D` steps of the stretch, `D` the steps the shells need from level 1 (nothing is
//!   assumed about the level before the window);
//! * the whole stretch, from the level the stretch is entered at (the start's level, or the
//!   previous joint's `ℓ·ρ²`), when that reaches `ℓ*` within the stretch.
//!
//! The shorter window of the best box wins. The bound at the joint is then known in advance,
//! and so is the next stretch's entry level; the solved plan is re-checked by
//! [`crate::switching::track_levels`] on its actual reference, which can only be as good or
//! better (more of its steps may lie in a box than the window asks).

use super::{Schedule, TrajoptProblem};
use crate::reference_box::ReferenceBox;
use crate::switching::{best_level_after, inclusion_ratio, switch_level_of_ratio};
use funnel_core::{Region, ShellRate};

/// Samples `k0..=k1` (and the inputs of steps `k0..k1`) inside a box.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DwellBox {
    pub k0: usize,
    pub k1: usize,
    /// The generator of the stretch (whose between-samples margins tighten the box).
    pub generator: usize,
    pub state_lo: Vec<f64>,
    pub state_hi: Vec<f64>,
    pub input_lo: Vec<f64>,
    pub input_hi: Vec<f64>,
}

/// The level bound after `steps` steps from `level`, every step's reference in the box of
/// `shells` (all certified, one region).
fn level_in_box(shells: &[&ShellRate], level: f64, steps: usize, h: f64) -> f64 {
    (0..steps).fold(level, |l, _| best_level_after(shells.iter().copied(), l, h))
}

/// The steps from `level` until the bound is at most `target`, if it ever gets there.
fn steps_to(shells: &[&ShellRate], level: f64, target: f64, h: f64, max: usize) -> Option<usize> {
    let mut l = level;
    for k in 0..=max {
        if l <= target {
            return Some(k);
        }
        l = best_level_after(shells.iter().copied(), l, h);
    }
    None
}

/// The dwell windows of a schedule (see the module doc), or why it cannot switch soundly.
pub(crate) fn dwell_windows(p: &TrajoptProblem, s: &Schedule, gos: &[usize]) -> Result<Vec<DwellBox>, String> {
    let n = p.model.n();
    let mut bounds = vec![0];
    bounds.extend(&s.switch_steps);
    bounds.push(p.n_steps);
    let first = &p.evaluators[gos[0]];
    let zero = vec![0.0; first.num_errors()];
    let mut level = first.value(0.0, &zero, &p.start).map_err(|e| e.to_string())? / first.beta();
    let mut out = Vec::new();
    for j in 0..s.switch_steps.len() {
        let (a, b) = (bounds[j], bounds[j + 1]);
        let (ga, gb) = (gos[a], gos[b]);
        let (ea, eb) = (&p.evaluators[ga], &p.evaluators[gb]);
        let rho = inclusion_ratio(ea, 0.0, eb, 0.0, &p.start).map_err(|e| e.to_string())?;
        let quadratic = ea.is_quadratic_form() && eb.is_quadratic_form();
        let target = switch_level_of_ratio(rho, quadratic);
        if target >= 1.0 {
            level = if quadratic { rho * rho } else { 1.0 };
            continue;
        }
        if target <= 0.0 {
            return Err(format!(
                "the switch {ga} → {gb} at step {b}: funnel {ga} is not inside funnel {gb} (ratio {rho:.3}) and V̂ is not a quadratic form, so no dwell can help"
            ));
        }
        let shells: Vec<&ShellRate> = p.generators[ga].certificate.shells.iter().filter(|s| s.is_certified()).collect();
        let mut regions: Vec<&Region> = Vec::new();
        for sh in &shells {
            if !regions.contains(&&sh.region) {
                regions.push(&sh.region);
            }
        }
        let len = b - a;
        let mut best: Option<(usize, usize, f64, &Region)> = None; // (window steps, k0, end level, region)
        for r in regions {
            let group: Vec<&ShellRate> = shells.iter().copied().filter(|s| &s.region == r).collect();
            let mut candidates = Vec::new();
            if let Some(d) = steps_to(&group, 1.0, target, p.h, len) {
                candidates.push((d, b - d, level_in_box(&group, 1.0, d, p.h)));
            }
            // From the entry level the whole stretch must be in the box (the bound climbs to 1
            // on any step outside it).
            if steps_to(&group, level, target, p.h, len).is_some() {
                candidates.push((len, a, level_in_box(&group, level, len, p.h)));
            }
            for (d, k0, end) in candidates {
                if best.as_ref().is_none_or(|(bd, _, _, _)| d < *bd) {
                    best = Some((d, k0, end, r));
                }
            }
        }
        let Some((_, k0, end, region)) = best else {
            return Err(format!(
                "the switch {ga} → {gb} at step {b} needs V̂_{ga}/β ≤ {target:.4} (inclusion ratio {rho:.3}); no certified shell of generator {ga} gets there within its {len}-step stretch (add shells with `funnel dwell`, or lengthen the stretch)"
            ));
        };
        let g = &p.generators[ga];
        let rb = ReferenceBox::of(g, region);
        if let Some(i) = (0..n)
            .find(|&i| (rb.state_lo[i].is_finite() || rb.state_hi[i].is_finite()) && !p.limits[ga].chord[i].is_finite())
        {
            return Err(format!(
                "generator {ga}'s shell box bounds `{}`, whose second derivative its region does not bound: the reference could leave the box between samples",
                g.ref_state_vars[i]
            ));
        }
        let dbx = DwellBox {
            k0,
            k1: b,
            generator: ga,
            state_lo: rb.state_lo,
            state_hi: rb.state_hi,
            input_lo: rb.input_lo,
            input_hi: rb.input_hi,
        };
        out.push(dbx);
        level = end * rho * rho;
    }
    Ok(out)
}
