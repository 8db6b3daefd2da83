//! The polynomials a program hands out with their own unknowns: an SOS polynomial
//! `σ = mᵀQm, Q ⪰ 0` ([`SosPolynomial`], an S-procedure multiplier) and a polynomial whose
//! coefficients are parameters ([`ParameterPolynomial`]).

use super::gram::upper_index;
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Param, Var};
use crate::poly::AffinePolynomial;
use funnel_core::{Monomial, Polynomial};

/// An SOS polynomial `σ(z) = m(z)ᵀ Q m(z)`, `Q ⪰ 0`, with its own Gram matrix — the S-procedure
/// multiplier. Use [`SosPolynomial::polynomial`] in expressions.
#[derive(Clone, Debug)]
pub struct SosPolynomial {
    pub(super) poly: AffinePolynomial,
    pub(crate) gram: usize,
    pub(super) first: u32,
    pub(super) order: usize,
}

impl SosPolynomial {
    /// `mᵀQm` with the Gram entries as decision variables.
    pub fn polynomial(&self) -> &AffinePolynomial {
        &self.poly
    }

    /// Order `N` of the Gram matrix (the basis size).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The decision variable of the Gram entry `Q_ij` (`Q_ji` is the same variable); `None`
    /// out of range.
    pub fn entry(&self, i: usize, j: usize) -> Option<Var> {
        if i >= self.order || j >= self.order {
            return None;
        }
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        Some(Var(self.first + upper_index(i, j) as u32))
    }
}

/// A polynomial whose coefficients are parameters: a *fixed* polynomial (e.g. `V̂` in the
/// controller step of bilinear alternation) whose coefficients can be replaced between solves
/// without rebuilding the program. Its support is fixed when it is created.
#[derive(Clone, Debug)]
pub struct ParameterPolynomial {
    pub(super) vars: Vec<String>,
    pub(super) terms: Vec<(Monomial, Param)>,
}

impl ParameterPolynomial {
    /// `Σ θ_α z^α` as an affine polynomial (no decision variables).
    pub fn polynomial(&self) -> AffinePolynomial {
        AffinePolynomial::from_terms(
            self.vars.clone(),
            self.terms.iter().map(|(m, p)| (m.exponents().to_vec(), AffineExpr::from(*p))),
        )
        .expect("unique vars")
    }

    /// The variables.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// The monomials and their parameters.
    pub fn terms(&self) -> &[(Monomial, Param)] {
        &self.terms
    }

    /// The parameter values that make this polynomial equal to `q` (monomials of the support
    /// that `q` lacks get 0).
    ///
    /// Fails if `q` has a term outside the support or a variable this polynomial lacks.
    pub fn assignment(&self, q: &Polynomial) -> Result<Vec<(Param, f64)>> {
        let q = q.with_vars(&self.vars)?;
        let mut out: Vec<(Param, f64)> = self.terms.iter().map(|(_, p)| (*p, 0.0)).collect();
        for (m, c) in q.terms() {
            match self.terms.iter().position(|(mm, _)| mm == m) {
                Some(k) => out[k].1 = c,
                None => {
                    return Err(SosError::Malformed(format!(
                        "term {c}*{} is outside the support of the parameter polynomial; create \
                         it with a larger degree or support",
                        m.display(&self.vars)
                    )))
                }
            }
        }
        Ok(out)
    }
}
