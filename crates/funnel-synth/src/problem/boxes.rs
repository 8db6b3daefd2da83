//! The S-procedure on the region's boxes ([`OnBoxes`]): a condition required nonnegative where
//! every box polynomial is, with SOS multipliers of a degree that reaches the condition's, and
//! imposed at both ends of a horizon.

use super::formulation::{Formulation, TIME};
use crate::error::{Result, SynthError};
use funnel_sos::basis::full_basis;
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::SosProgram;

/// Where a condition must hold, and how the S-procedure proves it there: on the set
/// `{g_k ≥ 0 for every k}` (the region's boxes), with SOS multipliers `μ_k` of `degree` in
/// `vars`. With `split` (a condition invariant under the formulation's symmetry) the
/// multipliers and the condition's Gram matrix are block-diagonal over the parity classes of
/// their bases.
pub(crate) struct OnBoxes<'a> {
    /// The box polynomials `g_k`.
    pub g: &'a [AffinePolynomial],
    /// The variables of the multipliers.
    pub vars: &'a [String],
    /// The multipliers' degree.
    pub degree: u32,
    /// Block-diagonal Grams under the symmetry.
    pub split: bool,
}

impl OnBoxes<'_> {
    /// Adds "`p ≥ 0` on the boxes", named `name`: `p − Σ μ_k g_k` SOS, `μ_k` SOS.
    pub(crate) fn require_nonnegative(
        &self,
        prog: &mut SosProgram,
        f: &Formulation,
        name: &str,
        p: AffinePolynomial,
    ) -> Result<()> {
        add_with_boxes(prog, f, name, p, self)
    }
}

/// The degree of the box multipliers of a condition of degree `p_degree`: `degree`, or more
/// where `μ_k g_k` would not reach the condition's degree. A box term must be able to dominate
/// the condition's leading terms: with `V̂ = eᵀP(x_r)e` of degree `2 + d`, `λ(V̂ − 1)` has degree
/// `4 + d`, and multipliers of degree 2 leave every Gram block that carries a leading reference
/// monomial singular (measured on the pendulum with `P(θ_r)`: Gram margins −10⁻⁶, no robust
/// certificate at any `p`). For every condition with `V̂ = eᵀPe` the given degree already
/// reaches the condition's, so nothing changes there.
fn multiplier_degree(degree: u32, p_degree: u32, g: &[AffinePolynomial]) -> u32 {
    let box_degree = g.iter().map(AffinePolynomial::degree).max().unwrap_or(0);
    let needed = p_degree.saturating_sub(box_degree);
    degree.max(needed.div_ceil(2) * 2)
}

/// [`OnBoxes::require_nonnegative`].
fn add_with_boxes(prog: &mut SosProgram, f: &Formulation, name: &str, p: AffinePolynomial, on: &OnBoxes) -> Result<()> {
    let (g, vars) = (on.g, on.vars);
    // The multipliers do not depend on t, and the condition is imposed at fixed clocks.
    let p_degree = if f.horizon.is_some() { p.substitute(TIME, 1.0).degree() } else { p.degree() };
    let degree = multiplier_degree(on.degree, p_degree, g);
    let split = on.split && f.symmetry.is_some();
    let mut rest = p;
    for gk in g {
        let mu = if split {
            prog.new_sos_polynomial_with_blocks(
                &Formulation::refs(vars),
                &f.blocks(vars, full_basis(vars.len(), 0, degree / 2)),
            )?
        } else {
            prog.new_sos_polynomial(&Formulation::refs(vars), degree)?.polynomial().clone()
        };
        rest = &rest - &mu.try_mul(gk)?;
    }
    // With a horizon only V̂ depends on t, affinely, so `rest = A(z) + t·B(z)`: it is
    // nonnegative for every t ∈ [0, T] iff it is at t = 0 and t = T. Two SOS constraints in z
    // replace one in (z, t) — no t in any Gram basis, and no multiplier of t(T − t).
    let ends: Vec<(String, AffinePolynomial)> = match f.horizon {
        Some(_) if rest.degree_in(TIME) > 0 => {
            if rest.degree_in(TIME) > 1 {
                return Err(SynthError::Spec(format!(
                    "condition `{name}` has degree {} in t: the time-varying formulation needs it affine",
                    rest.degree_in(TIME)
                )));
            }
            f.check_times().into_iter().map(|t| (format!("{name} (t = {t})"), rest.substitute(TIME, t))).collect()
        }
        _ => vec![(name.to_string(), rest)],
    };
    for (name, rest) in &ends {
        if split {
            let used = rest.used_vars();
            let q = rest.with_vars(&used)?;
            let support: Vec<funnel_core::Monomial> = q.terms().map(|(m, _)| m.clone()).collect();
            let basis = funnel_sos::basis::newton_basis(&support);
            prog.add_sos_with_blocks(name, &q, &Formulation::refs(&used), &f.blocks(&used, basis))?;
        } else {
            prog.add_sos_named(name, rest)?;
        }
    }
    Ok(())
}
