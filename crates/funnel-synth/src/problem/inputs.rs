//! The input limits both steps impose ([`InputLimits`]): inside the funnel every input stays
//! within its bounds once `γ ≤ 0`.

use super::boxes::OnBoxes;
use super::formulation::Formulation;
use super::region::RegionParams;
use crate::error::Result;
use crate::spec::SynthesisSpec;
use funnel_core::Polynomial;
use funnel_sos::expr::Var;
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::SosProgram;

/// The input limits of both steps: for every input `j` with `u_j ∈ [lo, hi]` (`ρ` its
/// half-width), `hi + γρ − K̂_j − σ⁺_j(1 − V̂) ≥ 0` and `K̂_j − lo + γρ − σ⁻_j(1 − V̂) ≥ 0` on the
/// region's boxes: inside the funnel the input stays within its limits once `γ ≤ 0`.
pub(super) struct InputLimits<'a> {
    /// `γ`.
    pub(super) gamma: Var,
    /// `V̂` (fixed or a decision polynomial, by step).
    pub(super) v: &'a AffinePolynomial,
    /// `K̂` without its feed-forward term.
    pub(super) k: &'a [AffinePolynomial],
    /// `σ⁺_0, σ⁻_0, σ⁺_1, …`.
    pub(super) sigma: &'a [AffinePolynomial],
}

/// Adds the [`InputLimits`] to `prog`, over the region `rp` sets.
pub(super) fn input_constraints(
    prog: &mut SosProgram,
    f: &Formulation,
    spec: &SynthesisSpec,
    rp: &RegionParams,
    limits: InputLimits,
) -> Result<()> {
    let InputLimits { gamma, v, k, sigma } = limits;
    let g = rp.boxes(f, &f.ivars)?;
    let on = OnBoxes { g: &g, vars: &f.ivars, degree: spec.degree_input_multiplier, split: false };
    let one_minus_v = &AffinePolynomial::from(1.0) - v;
    for (j, kj) in k.iter().enumerate() {
        let kj = &match &f.feedforward[j] {
            Some(u) => kj + &AffinePolynomial::from(&Polynomial::var(u)),
            None => kj.clone(),
        };
        let b = f.input_bounds[j];
        let rho = 0.5 * b.width();
        let up = &(&AffinePolynomial::from(b.hi) + &(AffinePolynomial::from(gamma) * rho)) - kj;
        let up = &up - &sigma[2 * j].try_mul(&one_minus_v)?;
        on.require_nonnegative(prog, f, &format!("input {j} upper"), up)?;
        let lo = &(kj - &AffinePolynomial::from(b.lo)) + &(AffinePolynomial::from(gamma) * rho);
        let lo = &lo - &sigma[2 * j + 1].try_mul(&one_minus_v)?;
        on.require_nonnegative(prog, f, &format!("input {j} lower"), lo)?;
    }
    Ok(())
}
