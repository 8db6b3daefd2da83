//! The switching test between two generators.
//!
//! Switching from generator A to generator B at reference state `x_r` is safe when A's funnel
//! there lies inside B's,
//!
//! ```text
//! { e : V̂_A(t_A, e, x_r) ≤ β_A }  ⊆  { e : V̂_B(t_B, e, x_r) ≤ β_B },
//! ```
//!
//! and the reference is admissible for both (checked by the caller): the state, inside A's
//! funnel at the switch, is then inside B's, whose guarantee takes over.
//!
//! For `V̂` quadratic in `e` both funnels are ellipsoids `E_A = c_A + Σ_A^{1/2} B` and
//! `E_B = c_B + Σ_B^{1/2} B`. In the coordinates `y = L_B⁻¹ (e − c_B)`, `Σ_B = L_B L_Bᵀ`, `E_B` is
//! the unit ball and `E_A` the ellipsoid with centre `c' = L_B⁻¹ (c_A − c_B)` and shape
//! `S = L_B⁻¹ Σ_A L_B⁻ᵀ`; so `E_A ⊆ E_B` if `|c'| + √λ_max(S) ≤ 1`. For concentric funnels
//! (`c' = 0`, every generator synthesis makes today) this is exact: it is the generalised
//! eigenvalue test `λ_max(Σ_A, Σ_B) ≤ 1`. Off-centre it is sufficient, never wrong.
//!
//! # Switching back: levels and dwell times
//!
//! For two fixed funnels the inclusion cannot hold both ways, so a plan A → B → A needs more
//! than the whole funnels. The rule tracks a **level bound** `ℓ(t) ≥ V̂(e(t))/β` of the
//! current generator along the plan (`track_levels`):
//!
//! * it starts at the start's level (0 when the plan starts at the true start);
//! * over a step whose reference stays in the box of a certified shell decrease
//!   ([`ShellRate`]: `dV̂/dt ≤ −r·β` on `c·β ≤ V̂ ≤ β`), `ℓ ← max(c, ℓ − r·h)`, taking the
//!   best of the shells that hold; over a step where none holds, `ℓ ← 1` (only the whole
//!   funnel is invariant);
//! * at a joint A → B, for quadratic forms `V̂ = eᵀPe`, `{V̂_A ≤ ℓβ_A} = √ℓ·E_A`, so B's level
//!   is `ℓ_B = ℓ·ρ²` with `ρ` the inclusion ratio above ([`entry_level`]); the switch is sound
//!   when `ℓ_B ≤ 1 − margin` — the state is inside B's funnel, whose guarantee takes over.
//!
//! With no shells this is the whole-funnel test (`ℓ = 1`, `ρ ≤ 1`), so plans of the RRT are
//! judged as before. A reference "stays in a box over a step" when both samples do with the
//! between-samples margin `m_i` of each state (`|x_r,i(t) − chord| ≤ m_i`; for a `C²`
//! reference with `|ẍ_r,i| ≤ M_i`, `m_i = M_i h²/8`) and the held input does.

use funnel_core::{CoreError, FunnelEvaluator, FunnelGenerator, ShellRate};

/// Relative margin the inclusion must hold by, so that rounding cannot accept a switch that
/// fails by a hair.
pub const SWITCH_MARGIN: f64 = 1e-9;

/// How far A's funnel is inside B's: `|c'| + √λ_max(S)` (≤ 1 means inside; see the module
/// doc). Both evaluators must have the same error variables.
pub fn inclusion_ratio(
    a: &FunnelEvaluator,
    t_a: f64,
    b: &FunnelEvaluator,
    t_b: f64,
    xr: &[f64],
) -> Result<f64, CoreError> {
    let n = a.num_errors();
    if b.num_errors() != n {
        return Err(CoreError::Generator(format!(
            "the generators have {n} and {} error variables; a switch needs the same errors",
            b.num_errors()
        )));
    }
    if !b.projection_is_exact() {
        // B's projection would be an outer bound of its funnel: A inside it says nothing.
        return Err(CoreError::Generator(
            "switching into a generator whose V̂ has terms of degree 3 or 4 in the errors is not supported: only an outer ellipse of its funnel is known"
                .into(),
        ));
    }
    let all: Vec<usize> = (0..n).collect();
    let ea = a.project(t_a, xr, &all)?;
    let eb = b.project(t_b, xr, &all)?;
    let lb = eb
        .shape
        .clone()
        .cholesky()
        .ok_or_else(|| CoreError::Generator("funnel B's shape is not positive definite".into()))?
        .l();
    let lb_inv = lb.try_inverse().ok_or_else(|| CoreError::Generator("funnel B's shape is singular".into()))?;
    let c = &lb_inv * (&ea.center - &eb.center);
    let s = &lb_inv * &ea.shape * lb_inv.transpose();
    let s = 0.5 * (&s + s.transpose());
    let lmax = s.symmetric_eigenvalues().iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    Ok(c.norm() + lmax.max(0.0).sqrt())
}

/// True if switching from A (at its clock `t_a`) to B (at `t_b`) at reference state `x_r` is
/// safe: A's funnel lies inside B's with the margin [`SWITCH_MARGIN`].
pub fn can_switch(a: &FunnelEvaluator, t_a: f64, b: &FunnelEvaluator, t_b: f64, xr: &[f64]) -> Result<bool, CoreError> {
    Ok(inclusion_ratio(a, t_a, b, t_b, xr)? <= 1.0 - SWITCH_MARGIN)
}

/// The highest level of A's funnel (a fraction of `β_A`) from which a switch into B at `x_r`
/// is sound: 1 when A's whole funnel lies inside B's (`ρ ≤ 1 − margin`); for quadratic forms
/// `ℓ* = (1 − 2·margin)/ρ²`, since `{V̂_A ≤ ℓβ_A} = √ℓ·E_A` ([`entry_level`]); 0 otherwise (no
/// level of a funnel that is not a quadratic form is known to fit). A shell of A at a level
/// below `ℓ*` whose box holds the reference for its dwell time makes the switch sound.
pub fn switch_level(
    a: &FunnelEvaluator,
    t_a: f64,
    b: &FunnelEvaluator,
    t_b: f64,
    xr: &[f64],
) -> Result<f64, CoreError> {
    let rho = inclusion_ratio(a, t_a, b, t_b, xr)?;
    Ok(switch_level_of_ratio(rho, a.is_quadratic_form() && b.is_quadratic_form()))
}

/// [`switch_level`] from the inclusion ratio `ρ` already computed, and whether both `V̂` are
/// quadratic forms.
pub(crate) fn switch_level_of_ratio(rho: f64, quadratic_forms: bool) -> f64 {
    if rho <= 1.0 - SWITCH_MARGIN {
        1.0
    } else if quadratic_forms {
        (1.0 - 2.0 * SWITCH_MARGIN) / (rho * rho)
    } else {
        0.0
    }
}

/// A switch A → B at the clocks that suit it best.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestSwitch {
    /// [`switch_level`] there.
    pub level: f64,
    /// A's clock (0 for a time-invariant generator).
    pub t_a: f64,
    /// B's clock.
    pub t_b: f64,
}

/// The highest [`switch_level`] of A into B at `x_r` over the clocks a planner may choose:
/// `clocks` evenly spaced samples of each time-varying generator's horizon `[0, T]` (both ends
/// included; 0 alone for a time-invariant one). A planner that enters B at another clock, or
/// leaves A at another, sees another level; this is for choosing which shells to certify, and
/// the plan's own check (`track_levels`) decides soundness.
pub fn best_switch(
    a: &FunnelGenerator,
    ea: &FunnelEvaluator,
    b: &FunnelGenerator,
    eb: &FunnelEvaluator,
    xr: &[f64],
    clocks: usize,
) -> Result<BestSwitch, CoreError> {
    let grid = |g: &FunnelGenerator| -> Vec<f64> {
        match g.horizon {
            Some(h) if g.time_varying && clocks >= 2 => {
                (0..clocks).map(|k| h * k as f64 / (clocks - 1) as f64).collect()
            }
            _ => vec![0.0],
        }
    };
    let mut best = BestSwitch { level: f64::NEG_INFINITY, t_a: 0.0, t_b: 0.0 };
    for &t_a in &grid(a) {
        for &t_b in &grid(b) {
            let level = switch_level(ea, t_a, eb, t_b, xr)?;
            if level > best.level {
                best = BestSwitch { level, t_a, t_b };
            }
        }
    }
    Ok(best)
}

/// The smallest level (a fraction of `β_B`) of B's funnel that holds A's sublevel set
/// `{V̂_A ≤ ℓ_A·β_A}` at `x_r`: `ℓ_A·ρ²` when both `V̂` are quadratic forms (exact for them), else
/// 1 if A's whole funnel lies inside B's (`ρ ≤ 1`, whatever `ℓ_A ≤ 1`) and `∞` if not.
pub fn entry_level(
    a: &FunnelEvaluator,
    t_a: f64,
    level_a: f64,
    b: &FunnelEvaluator,
    t_b: f64,
    xr: &[f64],
) -> Result<f64, CoreError> {
    let rho = inclusion_ratio(a, t_a, b, t_b, xr)?;
    if a.is_quadratic_form() && b.is_quadratic_form() {
        Ok(level_a.clamp(0.0, 1.0) * rho * rho)
    } else if rho <= 1.0 - SWITCH_MARGIN {
        Ok(1.0)
    } else {
        Ok(f64::INFINITY)
    }
}

/// One stretch of a plan under one generator, as the level rule sees it: samples every `dt`
/// from the joint that starts it to the one that ends it, inputs held over each step.
#[derive(Clone, Copy, Debug)]
pub struct LevelStretch<'a> {
    /// The generator (its shells are read from its certificate).
    pub generator: &'a FunnelGenerator,
    /// Its evaluator.
    pub evaluator: &'a FunnelEvaluator,
    /// The generator's clock at the stretch's start.
    pub clock0: f64,
    /// The step, seconds.
    pub dt: f64,
    /// Reference states at the samples (at least one).
    pub states: &'a [Vec<f64>],
    /// Reference inputs, one per step (`states.len() − 1`).
    pub inputs: &'a [Vec<f64>],
    /// Per reference state, how far the reference can leave the chord between two samples.
    pub between: &'a [f64],
}

/// The level rule at one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLevel {
    /// The stretch the joint ends (the next one starts there).
    pub stretch: usize,
    /// The level bound of the old generator at the joint.
    pub level_before: f64,
    /// The level of the new generator's funnel that holds it ([`entry_level`]).
    pub level_after: f64,
    /// The inclusion ratio `ρ` of the whole funnels.
    pub inclusion_ratio: f64,
    /// `level_after ≤ 1 − SWITCH_MARGIN`.
    pub passes: bool,
}

/// The level bound along a whole plan.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelReport {
    /// Every joint, in order.
    pub joints: Vec<JointLevel>,
    /// Per stretch, the level bound at each sample.
    pub levels: Vec<Vec<f64>>,
}

impl LevelReport {
    /// Every joint passes.
    pub fn passes(&self) -> bool {
        self.joints.iter().all(|j| j.passes)
    }
}

/// Whether the reference of step `k` of a stretch stays in `shell`'s box (see the module doc).
pub(crate) fn shell_holds(s: &LevelStretch, shell: &ShellRate, k: usize) -> bool {
    let g = s.generator;
    shell.region.bounds().iter().enumerate().all(|(bi, b)| {
        let (lo, hi) = shell.region.bounds_at(bi, 0.0);
        if let Some(i) = g.ref_state_vars.iter().position(|v| *v == b.name) {
            let m = s.between.get(i).copied().unwrap_or(f64::INFINITY);
            [&s.states[k], &s.states[k + 1]].iter().all(|x| lo + m <= x[i] && x[i] <= hi - m)
        } else if let Some(j) = g.ref_input_vars.iter().position(|v| *v == b.name) {
            lo <= s.inputs[k][j] && s.inputs[k][j] <= hi
        } else {
            false
        }
    })
}

/// The level bound after a step of `h` seconds from `level` with the reference in the boxes of
/// `shells` (all of them apply): the best of `max(c, ℓ − r·h)`, or 1 when none applies.
pub(crate) fn best_level_after<'a>(shells: impl IntoIterator<Item = &'a ShellRate>, level: f64, h: f64) -> f64 {
    shells.into_iter().map(|sh| sh.level_after(level, h)).fold(1.0, f64::min)
}

/// The level bound after step `k` of a stretch from `level`: the best certified shell whose
/// box holds the step's reference, or 1 when none does.
pub(crate) fn level_after_step(s: &LevelStretch, level: f64, k: usize) -> f64 {
    best_level_after(
        s.generator.certificate.shells.iter().filter(|sh| sh.is_certified() && shell_holds(s, sh, k)),
        level,
        s.dt,
    )
}

/// The level rule along a plan (see the module doc): the level bound of every sample from
/// `start_level` (the true start's `V̂/β` under the first generator), and the test at every
/// joint, at the reference where the stretches meet (the last sample of one, the first of the
/// next). Where the same generator goes on (the same `&FunnelGenerator`, at the clock it
/// reached if it is time-varying) there is no joint: the level carries over. Shells of generators whose `V̂` is not a quadratic form are still used along a
/// stretch; at their joints only the whole-funnel test applies ([`entry_level`]).
pub(crate) fn track_levels(stretches: &[LevelStretch], start_level: f64) -> Result<LevelReport, CoreError> {
    let mut report = LevelReport { joints: vec![], levels: vec![] };
    let mut level = start_level;
    if !(0.0..=1.0).contains(&level) {
        return Err(CoreError::Generator(format!(
            "the start's level V̂/β = {start_level} is outside [0, 1]: the start is not in the first funnel"
        )));
    }
    for (j, s) in stretches.iter().enumerate() {
        if s.states.is_empty() || s.inputs.len() + 1 != s.states.len() {
            return Err(CoreError::Generator(format!(
                "stretch {j}: {} samples and {} inputs (one input per step)",
                s.states.len(),
                s.inputs.len()
            )));
        }
        let mut levels = vec![level];
        for k in 0..s.inputs.len() {
            level = level_after_step(s, level, k);
            levels.push(level);
        }
        report.levels.push(levels);
        if let Some(next) = stretches.get(j + 1) {
            let xr = s.states.last().expect("non-empty");
            let t_a = s.clock0 + s.inputs.len() as f64 * s.dt;
            // The same generator going on (a time-varying one at the clock it reached) is no
            // switch: the same funnel, the same level.
            let same = std::ptr::eq(s.generator, next.generator)
                && (!s.generator.time_varying || (next.clock0 - t_a).abs() <= 1e-9 * (1.0 + t_a.abs()));
            if same {
                continue;
            }
            let rho = inclusion_ratio(s.evaluator, t_a, next.evaluator, next.clock0, xr)?;
            let after = entry_level(s.evaluator, t_a, level, next.evaluator, next.clock0, xr)?;
            report.joints.push(JointLevel {
                stretch: j,
                level_before: level,
                level_after: after,
                inclusion_ratio: rho,
                passes: after <= 1.0 - SWITCH_MARGIN,
            });
            level = after.min(1.0);
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use funnel_core::generator::{Certificate, FunnelGenerator, SystemRef, GENERATOR_FORMAT};
    use funnel_core::{ErrorMapKind, Interval, NamedBox, Polynomial, Region};

    /// A double-integrator-shaped generator with `V̂ = p00 e_x² + 2 p01 e_x e_v + p11 e_v² + lin·e_x`.
    fn generator(p: [f64; 3], lin: f64, beta: f64) -> FunnelEvaluator {
        generator_data(p, lin, beta).evaluator().unwrap()
    }

    fn generator_data(p: [f64; 3], lin: f64, beta: f64) -> FunnelGenerator {
        let ex = Polynomial::var("e_x");
        let evv = Polynomial::var("e_v");
        let v = &(&(&(p[0] * &ex.pow(2)) + &(&((2.0 * p[1]) * &ex) * &evv)) + &(p[2] * &evv.pow(2))) + &(lin * &ex);
        FunnelGenerator {
            format: GENERATOR_FORMAT.into(),
            name: "t".into(),
            system: SystemRef { name: "double_integrator".into(), spec: String::new() },
            error: ErrorMapKind::Difference,
            state_vars: vec!["x".into(), "v".into()],
            input_vars: vec!["u".into()],
            ref_state_vars: vec!["x_r".into(), "v_r".into()],
            ref_input_vars: vec!["u_r".into()],
            error_vars: vec!["e_x".into(), "e_v".into()],
            disturbance_vars: vec![],
            time_varying: false,
            horizon: None,
            v,
            beta,
            k: vec![Polynomial::var("u_r")],
            region: Region::constant(&NamedBox::new().with("u_r", -1.0, 1.0).unwrap()),
            input_bounds: vec![Interval::new(-1.0, 1.0)],
            disturbance_bounds: vec![],
            tracking_bounds: vec![None, None],
            certificate: Certificate::default(),
            extra: Default::default(),
        }
    }

    /// A shell of level `c` and rate `r` for references with `x_r ∈ [lo, hi]`.
    fn shell(c: f64, r: f64, lo: f64, hi: f64) -> ShellRate {
        ShellRate {
            level: c,
            rate: r,
            region: Region::constant(&NamedBox::new().with("x_r", lo, hi).unwrap()),
            check: funnel_core::generator::SosCheckLevel::Rigorous,
            sos_margins: vec![1e-3],
            // The switching rule reads the shell's record; re-checking a proof is funnel-synth's
            // (tests/tampering.rs), so these hand-made shells carry an empty point.
            proof: Some(funnel_core::SosPoint { layout: String::new(), values: vec![] }),
        }
    }

    #[test]
    fn the_switch_level_is_one_over_the_squared_inclusion_ratio() {
        // A: the disc of radius 1/2 (P = 4I); B: semi-axes 1 and 1/4 (P = diag(1, 16)); C: the
        // disc of radius 2 (P = I/4). A pokes out of B by ρ = 2 along e_v, and B out of A by
        // ρ = 2 along e_x; both fit inside C.
        let (a, b, c) = (
            generator([4.0, 0.0, 4.0], 0.0, 1.0),
            generator([1.0, 0.0, 16.0], 0.0, 1.0),
            generator([0.25, 0.0, 0.25], 0.0, 1.0),
        );
        let xr = [0.0, 0.0];
        let quarter = (1.0 - 2.0 * SWITCH_MARGIN) / 4.0;
        assert!((switch_level(&a, 0.0, &b, 0.0, &xr).unwrap() - quarter).abs() < 1e-12);
        assert!((switch_level(&b, 0.0, &a, 0.0, &xr).unwrap() - quarter).abs() < 1e-12);
        assert_eq!(switch_level(&a, 0.0, &c, 0.0, &xr).unwrap(), 1.0);
        assert_eq!(switch_level(&b, 0.0, &c, 0.0, &xr).unwrap(), 1.0);
        // The level it names is the one entry_level accepts: just below passes, just above not.
        let after = |l: f64| entry_level(&a, 0.0, l, &b, 0.0, &xr).unwrap();
        assert!(after(quarter) <= 1.0 - SWITCH_MARGIN && after(quarter * (1.0 + 1e-6)) > 1.0 - SWITCH_MARGIN);
        // A funnel that is not a quadratic form (a linear term moves its centre): no level is
        // known to fit, unless the whole funnel does.
        let off = generator([4.0, 0.0, 4.0], 0.5, 1.0);
        assert!(!off.is_quadratic_form());
        assert_eq!(switch_level(&off, 0.0, &b, 0.0, &xr).unwrap(), 0.0);
        assert_eq!(switch_level(&off, 0.0, &c, 0.0, &xr).unwrap(), 1.0);
        // Time-invariant generators: the one clock 0, whatever the grid.
        let (ga, gb) = (generator_data([4.0, 0.0, 4.0], 0.0, 1.0), generator_data([1.0, 0.0, 16.0], 0.0, 1.0));
        let best = best_switch(&ga, &a, &gb, &b, &xr, 11).unwrap();
        assert!((best.level - quarter).abs() < 1e-12 && best.t_a == 0.0 && best.t_b == 0.0, "{best:?}");
    }

    #[test]
    fn the_level_bound_falls_in_a_shell_box_and_resets_outside_it() {
        // A: the disc of radius 1/2 (P = 4I); B: semi-axes 1 in e_x and 1/4 in e_v
        // (P = diag(1, 16)). A pokes out of B along e_v (ρ = 2), so A → B needs ℓ_A ≤ 1/4.
        let mut a = generator_data([4.0, 0.0, 4.0], 0.0, 1.0);
        a.certificate.shells = vec![shell(0.2, 0.5, -1.0, 1.0)];
        let b = generator_data([1.0, 0.0, 16.0], 0.0, 1.0);
        let (ea, eb) = (a.evaluator().unwrap(), b.evaluator().unwrap());
        assert!(ea.is_quadratic_form() && eb.is_quadratic_form());
        let rho = inclusion_ratio(&ea, 0.0, &eb, 0.0, &[0.0, 0.0]).unwrap();
        assert!((rho - 2.0).abs() < 1e-12, "{rho}");
        let path = |xs: &[f64]| -> Vec<Vec<f64>> { xs.iter().map(|&x| vec![x, 0.0]).collect() };
        // Inside the box from level 1: 1 → 0.95 → 0.90 … down to the level 0.2, then held.
        let states = path(&[0.0; 21]);
        let inputs = vec![vec![0.0]; 20];
        fn stretch<'a>(
            g: &'a FunnelGenerator,
            e: &'a FunnelEvaluator,
            st: &'a [Vec<f64>],
            u: &'a [Vec<f64>],
        ) -> LevelStretch<'a> {
            LevelStretch {
                generator: g,
                evaluator: e,
                clock0: 0.0,
                dt: 0.1,
                states: st,
                inputs: u,
                between: &[0.0, 0.0],
            }
        }
        let bst = path(&[0.0, 0.0]);
        let bu = vec![vec![0.0]];
        let r = track_levels(&[stretch(&a, &ea, &states, &inputs), stretch(&b, &eb, &bst, &bu)], 1.0).unwrap();
        let l = &r.levels[0];
        assert!((l[1] - 0.95).abs() < 1e-12 && (l[16] - 0.2).abs() < 1e-12 && (l[20] - 0.2).abs() < 1e-12, "{l:?}");
        // At the joint: 0.2 · 2² = 0.8 ≤ 1, sound; B starts at 0.8.
        let j = &r.joints[0];
        assert!(j.passes && (j.level_after - 0.8).abs() < 1e-12, "{j:?}");
        assert!((r.levels[1][0] - 0.8).abs() < 1e-12);
        // One step outside the box at the end: the bound is 1 again, and the switch fails.
        let mut out = path(&[0.0; 21]);
        out[20][0] = 2.0;
        let r = track_levels(&[stretch(&a, &ea, &out, &inputs), stretch(&b, &eb, &bst, &bu)], 1.0).unwrap();
        assert_eq!(r.levels[0][20], 1.0);
        assert!(!r.passes() && (r.joints[0].level_after - 4.0).abs() < 1e-12);
        // The chord margin counts: a sample 0.05 inside the box with a margin of 0.1 is outside.
        let mut edge = path(&[0.0; 21]);
        edge[19][0] = 0.95;
        let wide = [0.1, 0.0];
        let s_edge = LevelStretch { between: &wide, ..stretch(&a, &ea, &edge, &inputs) };
        let r = track_levels(&[s_edge, stretch(&b, &eb, &bst, &bu)], 1.0).unwrap();
        assert_eq!(r.levels[0][19], 1.0, "the step into the sample at the edge");
        // From the start at level 0 the bound never exceeds the shell's level in the box.
        let r = track_levels(&[stretch(&a, &ea, &states, &inputs)], 0.0).unwrap();
        assert!(r.levels[0][1..].iter().all(|&l| (l - 0.2).abs() < 1e-12));
        // A shell that is not certified is ignored; a start outside the funnel is an error.
        a.certificate.shells[0].sos_margins = vec![-1.0];
        let r = track_levels(&[stretch(&a, &ea, &states, &inputs)], 0.0).unwrap();
        assert!(r.levels[0][1..].iter().all(|&l| l == 1.0));
        assert!(track_levels(&[stretch(&a, &ea, &states, &inputs)], 1.5).is_err());
    }

    #[test]
    fn a_growth_bound_raises_the_level_at_most_at_its_rate_and_the_same_generator_is_no_joint() {
        // A growth bound dV̂/dt ≤ 0.5β on 0.2 ≤ V̂/β ≤ 1: from 0 the bound jumps to the shell's
        // level, then grows by 0.5·h a step, capped at 1.
        let mut a = generator_data([4.0, 0.0, 4.0], 0.0, 1.0);
        a.certificate.shells = vec![shell(0.2, -0.5, -1.0, 1.0)];
        let ea = a.evaluator().unwrap();
        let states = vec![vec![0.0, 0.0]; 21];
        let inputs = vec![vec![0.0]; 20];
        let stretch = |s: &'_ [Vec<f64>], u: &'_ [Vec<f64>]| -> Vec<f64> {
            let l = LevelStretch {
                generator: &a,
                evaluator: &ea,
                clock0: 0.0,
                dt: 0.1,
                states: s,
                inputs: u,
                between: &[0.0, 0.0],
            };
            // The same generator twice in a row: no joint, the level carries over.
            let r = track_levels(&[l, l], 0.0).unwrap();
            assert!(r.joints.is_empty());
            r.levels.concat()
        };
        let l = stretch(&states, &inputs);
        assert!((l[1] - 0.25).abs() < 1e-12 && (l[16] - 0.2 - 0.05 * 16.0).abs() < 1e-12, "{l:?}");
        assert!(l[17..].iter().all(|&x| x == 1.0), "capped at the whole funnel: {l:?}");
        assert!((l[21] - l[20]).abs() < 1e-15 && l[21] == 1.0, "the second stretch goes on from the first");
    }

    #[test]
    fn the_generalised_eigenvalue_test_is_exact_for_concentric_funnels() {
        let xr = [0.0, 0.0];
        // A = {e : eᵀ diag(4, 4) e ≤ 1} (radius 1/2) inside B = unit disc: ratio 1/2.
        let a = generator([4.0, 0.0, 4.0], 0.0, 1.0);
        let b = generator([1.0, 0.0, 1.0], 0.0, 1.0);
        assert!((inclusion_ratio(&a, 0.0, &b, 0.0, &xr).unwrap() - 0.5).abs() < 1e-12);
        assert!(can_switch(&a, 0.0, &b, 0.0, &xr).unwrap());
        assert!(!can_switch(&b, 0.0, &a, 0.0, &xr).unwrap(), "the way back fails: B is larger");
        // A thin ellipse that pokes out of B along one axis: semi-axes 1.2 and 0.1.
        let thin = generator([1.0 / 1.44, 0.0, 100.0], 0.0, 1.0);
        let r = inclusion_ratio(&thin, 0.0, &b, 0.0, &xr).unwrap();
        assert!((r - 1.2).abs() < 1e-9, "{r}");
        // The same funnel, equal to B: the ratio is 1, which the margin refuses.
        assert!((inclusion_ratio(&b, 0.0, &b, 0.0, &xr).unwrap() - 1.0).abs() < 1e-12);
        assert!(!can_switch(&b, 0.0, &b, 0.0, &xr).unwrap());
        // A rotated ellipse: P = R diag(1/0.81, 1/0.01) Rᵀ at 45°, semi-axes 0.9 and 0.1 — inside.
        let (l1, l2) = (1.0 / 0.81, 100.0);
        let rot = generator([0.5 * (l1 + l2), 0.5 * (l1 - l2), 0.5 * (l1 + l2)], 0.0, 1.0);
        assert!((inclusion_ratio(&rot, 0.0, &b, 0.0, &xr).unwrap() - 0.9).abs() < 1e-9);
    }

    #[test]
    fn off_centre_funnels_are_judged_soundly() {
        let xr = [0.0, 0.0];
        let b = generator([1.0, 0.0, 1.0], 0.0, 1.0);
        // V = 16 e_x² − 8 e_x + 16 e_v² = 16 (e_x − 1/4)² + 16 e_v² − 1 ≤ 1: centre (1/4, 0),
        // radius √2/4 ≈ 0.354; it reaches 0.604 < 1 — inside.
        let a = generator([16.0, 0.0, 16.0], -8.0, 1.0);
        let r = inclusion_ratio(&a, 0.0, &b, 0.0, &xr).unwrap();
        assert!((r - (0.25 + 2f64.sqrt() / 4.0)).abs() < 1e-9, "{r}");
        // Shifted far enough to poke out (centre 0.75, radius 0.354): must be refused.
        let far = generator([16.0, 0.0, 16.0], -24.0, 1.0);
        assert!(!can_switch(&far, 0.0, &b, 0.0, &xr).unwrap());
        // Dense check that the sufficient test never accepts a funnel that pokes out.
        for k in 0..2000 {
            let th = k as f64 * std::f64::consts::TAU / 2000.0;
            // Boundary of `a`: centre (1/4, 0) plus radius √2/4 times (cos, sin).
            let e = [0.25 + 2f64.sqrt() / 4.0 * th.cos(), 2f64.sqrt() / 4.0 * th.sin()];
            assert!(b.value(0.0, &e, &xr).unwrap() <= 1.0);
        }
    }
}
