//! Constraints on a set by the S-procedure: `p ≥ 0` on `{z : g_i(z) ≥ 0 ∀i}` as
//! `p − Σ_i μ_i g_i SOS, μ_i SOS` ([`SosProgram::add_sos_on_set`]), on a box
//! ([`SosProgram::add_sos_on_box`]), and the box polynomial `(z − lo)(hi − z)` with bounds
//! that may be parameters ([`box_polynomial`]).

use super::polynomials::SosPolynomial;
use super::records::{SosConstraint, SosProgram};
use crate::error::{Result, SosError};
use crate::expr::AffineExpr;
use crate::poly::AffinePolynomial;
use funnel_core::{NamedBox, Polynomial};

/// The result of [`SosProgram::add_sos_on_set`] / [`SosProgram::add_sos_on_box`]: the main SOS
/// constraint `p − Σ μ_i g_i` and the multipliers `μ_i` (one per `g_i`).
#[derive(Clone, Debug)]
pub struct SosOnSet {
    /// The constraint `p − Σ μ_i g_i` SOS.
    pub constraint: SosConstraint,
    /// The SOS multipliers, in the order of the `g_i`.
    pub multipliers: Vec<SosPolynomial>,
}

impl SosProgram {
    /// Adds `p ≥ 0 on {z : g_i(z) ≥ 0 ∀i}` by the S-procedure:
    ///
    /// ```text
    /// p − Σ_i μ_i g_i  is SOS,   μ_i SOS of degree `multiplier_degree`
    /// ```
    ///
    /// in all variables of `p` and the `g_i`. The `g_i` must be fixed (they may depend on
    /// parameters, e.g. a box scaled by `p` in a bisection).
    pub fn add_sos_on_set(
        &mut self,
        p: &AffinePolynomial,
        g: &[AffinePolynomial],
        multiplier_degree: u32,
    ) -> Result<SosOnSet> {
        let name = format!("sos{}", self.sos.len());
        self.add_sos_on_set_named(&name, p, g, multiplier_degree)
    }

    /// [`Self::add_sos_on_set`] with a name for reports.
    pub fn add_sos_on_set_named(
        &mut self,
        name: &str,
        p: &AffinePolynomial,
        g: &[AffinePolynomial],
        multiplier_degree: u32,
    ) -> Result<SosOnSet> {
        if multiplier_degree % 2 == 1 {
            return Err(SosError::Malformed(format!(
                "S-procedure multipliers are SOS and have even degree; `{name}` asked for \
                 degree {multiplier_degree}"
            )));
        }
        let mut vars = p.used_vars();
        for (k, gi) in g.iter().enumerate() {
            if gi.has_decision_vars() {
                return Err(SosError::Malformed(format!(
                    "set constraint g[{k}] of `{name}` contains decision variables: the \
                     S-procedure term μ·g would be bilinear; make g fixed (parameters are fine)"
                )));
            }
            self.validate_poly(gi, &format!("g[{k}] of `{name}`"))?;
            for v in gi.used_vars() {
                if !vars.contains(&v) {
                    vars.push(v);
                }
            }
        }
        let var_refs: Vec<&str> = vars.iter().map(String::as_str).collect();
        let mut rest = p.clone();
        let mut multipliers = Vec::with_capacity(g.len());
        for gi in g {
            let mu = self.new_sos_polynomial(&var_refs, multiplier_degree)?;
            let gi_name = format!("{name}.mult{}", multipliers.len());
            self.grams[mu.gram].name = gi_name;
            rest = &rest - &mu.polynomial().try_mul(gi)?;
            multipliers.push(mu);
        }
        let constraint = self.add_sos_named(name, &rest)?;
        Ok(SosOnSet { constraint, multipliers })
    }

    /// Adds `p ≥ 0` on a box by the S-procedure with one SOS multiplier per
    /// `(z_i − lo_i)(hi_i − z_i) ≥ 0` ([`Self::add_sos_on_set`]).
    pub fn add_sos_on_box(&mut self, p: &AffinePolynomial, bx: &NamedBox, multiplier_degree: u32) -> Result<SosOnSet> {
        let g: Vec<AffinePolynomial> = bx
            .iter()
            .map(|(name, iv)| {
                let z = Polynomial::var(name);
                AffinePolynomial::from(&(&z - iv.lo) * &(iv.hi - &z))
            })
            .collect();
        if g.is_empty() {
            return Err(SosError::Malformed(
                "add_sos_on_box with an empty box: use add_sos for a global constraint".into(),
            ));
        }
        self.add_sos_on_set(p, &g, multiplier_degree)
    }
}

/// `(z − lo)(hi − z)` with bounds that are numbers or parameters — the box constraint of the
/// S-procedure, for boxes that change between solves (pass the results to
/// [`SosProgram::add_sos_on_set`]).
///
/// Fails if a bound contains decision variables.
pub fn box_polynomial(var: &str, lo: impl Into<AffineExpr>, hi: impl Into<AffineExpr>) -> Result<AffinePolynomial> {
    let (lo, hi) = (lo.into(), hi.into());
    if lo.has_decision_vars() || hi.has_decision_vars() {
        return Err(SosError::Malformed(format!("the bounds of `{var}` must be fixed numbers or parameters")));
    }
    let z = AffinePolynomial::from(Polynomial::var(var));
    let a = &z - &AffinePolynomial::constant(lo);
    let b = &AffinePolynomial::constant(hi) - &z;
    a.try_mul(&b)
}
