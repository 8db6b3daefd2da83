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

use funnel_core::{CoreError, FunnelEvaluator};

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

#[cfg(test)]
mod tests {
    use super::*;
    use funnel_core::generator::{Certificate, FunnelGenerator, SystemRef, GENERATOR_FORMAT};
    use funnel_core::{ErrorMapKind, Interval, NamedBox, Polynomial, Region};

    /// A double-integrator-shaped generator with `V̂ = p00 e_x² + 2 p01 e_x e_v + p11 e_v² + lin·e_x`.
    fn generator(p: [f64; 3], lin: f64, beta: f64) -> FunnelEvaluator {
        let ex = Polynomial::var("e_x");
        let evv = Polynomial::var("e_v");
        let v = &(&(&(p[0] * &ex.pow(2)) + &(&((2.0 * p[1]) * &ex) * &evv)) + &(p[2] * &evv.pow(2))) + &(lin * &ex);
        let g = FunnelGenerator {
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
        };
        g.evaluator().unwrap()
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
