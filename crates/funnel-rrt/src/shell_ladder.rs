//! Which shell levels a switch needs: the **ladder** of shell decreases that takes a
//! generator's level bound below the level from which its funnel fits inside another's
//! ([`crate::switching::switch_level`]). The planner only reads shells; they are certified by
//! SOS programs (`funnel_synth::shell`, `funnel dwell --into`, Python
//! `Generator.with_shells_into`), which take their levels from here.

use crate::switching::{best_switch, BestSwitch};
use funnel_core::{CoreError, FunnelGenerator, NamedBox};

/// The highest rung of a [`ladder`]: a shell just inside the funnel's boundary.
pub const LADDER_TOP: f64 = 0.95;

/// Fraction of the switch level the lowest rung of [`ladder_into`] goes down to: a shell's level
/// is the floor the level bound settles at, so it must lie strictly below the level the switch
/// needs; and the rate vanishes towards the floor, so not much below: 3 %.
pub const BELOW_SWITCH: f64 = 0.97;

/// Clocks sampled over a time-varying generator's horizon for its best switch.
const CLOCKS: usize = 21;

/// The levels of a ladder of `rungs` shells from [`LADDER_TOP`] down to `floor` (both
/// included), spaced geometrically: `c_k = top·(floor/top)^{k/(rungs−1)}`.
///
/// Why a ladder: a shell at level `c` bounds `dV̂/dt ≤ −r_c·β` on all of `c ≤ V̂/β ≤ 1`, so one
/// low shell brings the level down at its own (slow) rate the whole way; with several, the
/// level falls at the best rate of the shells below it. Why geometric: the certified rate
/// grows about in proportion to the level (the pendulum's: `r_c ≈ 0.7·c`), so the time from
/// `c_k` down to `c_{k+1}` under the rung `c_{k+1}` is `≈ (c_k/c_{k+1} − 1)/0.7`, the same for
/// every rung of a geometric ladder; with ratio `q` the ladder's dwell is `(1/q − 1)/ln(1/q)`
/// times that of a continuum of shells (8 % more at `q = 0.86`). An empty list when `floor` is
/// not in `(0, 1)`; `[floor]` when it is at or above the top or `rungs ≤ 1`.
pub fn ladder(floor: f64, rungs: usize) -> Vec<f64> {
    if !(floor > 0.0 && floor < 1.0) {
        return Vec::new();
    }
    if floor >= LADDER_TOP || rungs <= 1 {
        return vec![floor];
    }
    let ratio = floor / LADDER_TOP;
    let mut out: Vec<f64> = (0..rungs).map(|k| LADDER_TOP * ratio.powf(k as f64 / (rungs - 1) as f64)).collect();
    // The last rung is the floor itself, not the floor give or take a rounding.
    *out.last_mut().expect("rungs ≥ 2") = floor;
    out
}

/// The shells a switch from one generator into others needs ([`ladder_into`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LadderInto {
    /// The levels to certify (empty when the funnel fits whole inside every other).
    pub levels: Vec<f64>,
    /// The switch into the generator that needs the lowest level.
    pub switch: BestSwitch,
    /// Its index among the others.
    pub worst: usize,
}

/// The ladder of shell levels ([`ladder`], `rungs` of them) that takes `g`'s level bound below
/// [`BELOW_SWITCH`] times the level a switch into each of `others` needs ([`best_switch`] over
/// 21 clocks of a time-varying generator), at the reference in the middle of `bx` ∩ `g`'s
/// region at `t = 0` ([`FunnelGenerator::reference_centre`]). For `V̂` that does
/// not depend on the reference (every generator synthesis makes with `degree_v_ref = 0`) the
/// point does not matter. Errors: no others, another system's generator (other reference states or errors),
/// a switch no level can make sound (funnels that are not quadratic forms and do not nest).
pub fn ladder_into(
    g: &FunnelGenerator,
    others: &[FunnelGenerator],
    bx: &NamedBox,
    rungs: usize,
) -> Result<LadderInto, CoreError> {
    let bad = |m: String| CoreError::Generator(m);
    if others.is_empty() {
        return Err(bad("no generator to switch into".into()));
    }
    let xr = g.reference_centre(0.0, bx);
    let eg = g.evaluator()?;
    let mut worst: Option<(usize, BestSwitch)> = None;
    for (i, o) in others.iter().enumerate() {
        if o.ref_state_vars != g.ref_state_vars || o.error_vars != g.error_vars {
            return Err(bad(format!(
                "generator {i} has reference states {:?} and errors {:?}, this one {:?} and {:?}: a switch needs the same",
                o.ref_state_vars, o.error_vars, g.ref_state_vars, g.error_vars
            )));
        }
        let s = best_switch(g, &eg, o, &o.evaluator()?, &xr, CLOCKS)?;
        if worst.as_ref().is_none_or(|(_, w)| s.level < w.level) {
            worst = Some((i, s));
        }
    }
    let (worst, switch) = worst.expect("others is not empty");
    if switch.level <= 0.0 {
        return Err(bad(format!(
            "this funnel is not inside generator {worst}'s and one of them is not a quadratic form in the errors: no shell level is known to make the switch sound"
        )));
    }
    let levels = if switch.level >= 1.0 { Vec::new() } else { ladder(BELOW_SWITCH * switch.level, rungs) };
    Ok(LadderInto { levels, switch, worst })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ladder_is_geometric_from_the_top_to_the_floor() {
        let l = ladder(0.1, 5);
        assert_eq!(l.len(), 5);
        assert_eq!((l[0], l[4]), (LADDER_TOP, 0.1));
        let q: Vec<f64> = l.windows(2).map(|w| w[1] / w[0]).collect();
        assert!(q.iter().all(|r| (r - q[0]).abs() < 1e-12 && *r < 1.0), "{q:?}");
        assert!((q[0] - (0.1f64 / LADDER_TOP).powf(0.25)).abs() < 1e-12);
        assert_eq!(ladder(0.97, 5), vec![0.97]);
        assert_eq!(ladder(0.5, 1), vec![0.5]);
        for bad in [0.0, 1.0, -0.5, f64::NAN, 2.0] {
            assert!(ladder(bad, 5).is_empty(), "{bad}");
        }
    }
}
