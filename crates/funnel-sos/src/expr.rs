//! Decision variables, parameters and affine expressions.
//!
//! An [`AffineExpr`] is a finite sum
//!
//! ```text
//! e = Σ_k c_k · π_k(θ) · v_k,        v_k ∈ {1} ∪ {decision variables x_j}
//! ```
//!
//! where `θ` are the program's [`Param`]s (named *fixed* scalars) and each `π_k` is a monomial
//! in them (possibly `1`). For fixed `θ` the expression is affine in the decision variables `x`;
//! the dependence on `θ` may be polynomial (e.g. `lo·hi` for a parametrised box). This is what
//! lets a program be re-solved after changing fixed data: the symbolic structure (which
//! variable enters which row) is independent of `θ`, only the numbers change.
//!
//! A product of two expressions is allowed when at most one of them contains decision
//! variables ([`AffineExpr::try_mul`]); the product of two decision variables is bilinear and
//! rejected with [`SosError::Malformed`].

use crate::error::{Result, SosError};
use std::collections::BTreeMap;
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

/// A scalar decision variable of an [`SosProgram`](crate::SosProgram) (free scalars, the
/// coefficients of free polynomials and the entries of Gram matrices are all `Var`s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var(pub(crate) u32);

impl Var {
    /// The variable's column index in the assembled problem.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A named fixed scalar of an [`SosProgram`](crate::SosProgram) whose value can be changed
/// between solves without rebuilding the program ([`SosSolver::set_parameter`](crate::SosSolver::set_parameter)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Param(pub(crate) u32);

impl Param {
    /// The parameter's index in the program.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One term's key: the decision variable (`None` for the constant `1`) and the multiset of
/// parameter indices of its parameter monomial (sorted; empty for `1`).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct Key {
    pub var: Option<u32>,
    pub params: Vec<u32>,
}

/// An expression `Σ c_k · π_k(θ) · v_k`, affine in the decision variables for fixed parameters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AffineExpr {
    terms: BTreeMap<Key, f64>,
}

impl AffineExpr {
    /// The zero expression.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The constant `c`.
    pub fn constant(c: f64) -> Self {
        let mut e = Self::zero();
        e.add_term(Key { var: None, params: Vec::new() }, c);
        e
    }

    /// True if the expression is identically zero (no terms).
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Number of terms.
    pub fn num_terms(&self) -> usize {
        self.terms.len()
    }

    /// True if some term contains a decision variable.
    pub fn has_decision_vars(&self) -> bool {
        self.terms.keys().any(|k| k.var.is_some())
    }

    /// True if some term contains a parameter.
    pub fn has_params(&self) -> bool {
        self.terms.keys().any(|k| !k.params.is_empty())
    }

    /// The decision variables that occur, in index order, without repetition.
    pub fn decision_vars(&self) -> Vec<Var> {
        let mut v: Vec<Var> = self.terms.keys().filter_map(|k| k.var.map(Var)).collect();
        v.dedup();
        v
    }

    /// The constant value of a parameter-free, variable-free expression (`None` otherwise).
    pub fn as_constant(&self) -> Option<f64> {
        let mut c = 0.0;
        for (k, v) in &self.terms {
            if k.var.is_some() || !k.params.is_empty() {
                return None;
            }
            c += v;
        }
        Some(c)
    }

    /// `self += c · other`.
    pub fn add_scaled(&mut self, other: &AffineExpr, c: f64) {
        if c == 0.0 {
            return;
        }
        for (k, v) in &other.terms {
            self.add_term(k.clone(), v * c);
        }
    }

    /// `c · self`.
    pub fn scale(&self, c: f64) -> Self {
        if c == 0.0 {
            return Self::zero();
        }
        Self { terms: self.terms.iter().map(|(k, v)| (k.clone(), v * c)).collect() }
    }

    /// The product `self · other`, allowed when at most one factor contains decision variables
    /// (parameters may multiply anything).
    ///
    /// Fails with [`SosError::Malformed`] for a bilinear product of decision variables.
    pub fn try_mul(&self, other: &AffineExpr) -> Result<AffineExpr> {
        if self.has_decision_vars() && other.has_decision_vars() {
            return Err(SosError::Malformed(
                "product of two expressions that both contain decision variables is bilinear; \
                 fix one factor (make it a Param or a fixed polynomial) — e.g. alternate between \
                 the two unknowns as in bilinear alternation"
                    .into(),
            ));
        }
        let mut out = AffineExpr::zero();
        for (ka, va) in &self.terms {
            for (kb, vb) in &other.terms {
                let mut params = Vec::with_capacity(ka.params.len() + kb.params.len());
                params.extend_from_slice(&ka.params);
                params.extend_from_slice(&kb.params);
                params.sort_unstable();
                out.add_term(Key { var: ka.var.or(kb.var), params }, va * vb);
            }
        }
        Ok(out)
    }

    /// Evaluates at decision-variable values `x` (indexed by [`Var::index`]) and parameter
    /// values `theta` (indexed by [`Param::index`]). Indices out of range count as 0.
    pub fn eval(&self, x: &[f64], theta: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|(k, c)| {
                let v = match k.var {
                    Some(j) => x.get(j as usize).copied().unwrap_or(0.0),
                    None => 1.0,
                };
                let p: f64 = k.params.iter().map(|&i| theta.get(i as usize).copied().unwrap_or(0.0)).product();
                c * v * p
            })
            .sum()
    }

    pub(crate) fn terms(&self) -> impl Iterator<Item = (&Key, f64)> + '_ {
        self.terms.iter().map(|(k, v)| (k, *v))
    }

    pub(crate) fn add_term(&mut self, k: Key, c: f64) {
        funnel_core::polynomial::accumulate(&mut self.terms, k, c);
    }

    /// Largest variable and parameter index used (for validation against a program).
    pub(crate) fn max_indices(&self) -> (Option<u32>, Option<u32>) {
        let mv = self.terms.keys().filter_map(|k| k.var).max();
        let mp = self.terms.keys().flat_map(|k| k.params.iter().copied()).max();
        (mv, mp)
    }

    /// True if every coefficient is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.terms.values().all(|c| c.is_finite())
    }
}

impl fmt::Display for AffineExpr {
    /// `2*x3 + 0.5*θ1*x0 - 1` (decision variables `x<index>`, parameters `θ<index>`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        for (n, (k, c)) in self.terms.iter().enumerate() {
            if n > 0 {
                write!(f, " {} ", if *c < 0.0 { '-' } else { '+' })?;
                write!(f, "{}", c.abs())?;
            } else {
                write!(f, "{c}")?;
            }
            for p in &k.params {
                write!(f, "*θ{p}")?;
            }
            if let Some(v) = k.var {
                write!(f, "*x{v}")?;
            }
        }
        Ok(())
    }
}

impl From<f64> for AffineExpr {
    fn from(c: f64) -> Self {
        AffineExpr::constant(c)
    }
}

impl From<Var> for AffineExpr {
    fn from(v: Var) -> Self {
        let mut e = AffineExpr::zero();
        e.add_term(Key { var: Some(v.0), params: Vec::new() }, 1.0);
        e
    }
}

impl From<Param> for AffineExpr {
    fn from(p: Param) -> Self {
        let mut e = AffineExpr::zero();
        e.add_term(Key { var: None, params: vec![p.0] }, 1.0);
        e
    }
}

impl From<&AffineExpr> for AffineExpr {
    fn from(e: &AffineExpr) -> Self {
        e.clone()
    }
}

impl<T: Into<AffineExpr>> Add<T> for AffineExpr {
    type Output = AffineExpr;
    fn add(mut self, rhs: T) -> AffineExpr {
        self.add_scaled(&rhs.into(), 1.0);
        self
    }
}

impl<T: Into<AffineExpr>> Sub<T> for AffineExpr {
    type Output = AffineExpr;
    fn sub(mut self, rhs: T) -> AffineExpr {
        self.add_scaled(&rhs.into(), -1.0);
        self
    }
}

impl Mul<f64> for AffineExpr {
    type Output = AffineExpr;
    fn mul(self, rhs: f64) -> AffineExpr {
        self.scale(rhs)
    }
}

impl Mul<f64> for &AffineExpr {
    type Output = AffineExpr;
    fn mul(self, rhs: f64) -> AffineExpr {
        self.scale(rhs)
    }
}

impl Neg for AffineExpr {
    type Output = AffineExpr;
    fn neg(self) -> AffineExpr {
        self.scale(-1.0)
    }
}

impl Neg for &AffineExpr {
    type Output = AffineExpr;
    fn neg(self) -> AffineExpr {
        self.scale(-1.0)
    }
}

impl Add<&AffineExpr> for &AffineExpr {
    type Output = AffineExpr;
    fn add(self, rhs: &AffineExpr) -> AffineExpr {
        let mut out = self.clone();
        out.add_scaled(rhs, 1.0);
        out
    }
}

impl Sub<&AffineExpr> for &AffineExpr {
    type Output = AffineExpr;
    fn sub(self, rhs: &AffineExpr) -> AffineExpr {
        let mut out = self.clone();
        out.add_scaled(rhs, -1.0);
        out
    }
}

macro_rules! scalar_ops {
    ($t:ty) => {
        impl<T: Into<AffineExpr>> Add<T> for $t {
            type Output = AffineExpr;
            fn add(self, rhs: T) -> AffineExpr {
                AffineExpr::from(self) + rhs
            }
        }
        impl<T: Into<AffineExpr>> Sub<T> for $t {
            type Output = AffineExpr;
            fn sub(self, rhs: T) -> AffineExpr {
                AffineExpr::from(self) - rhs
            }
        }
        impl Mul<f64> for $t {
            type Output = AffineExpr;
            fn mul(self, rhs: f64) -> AffineExpr {
                AffineExpr::from(self).scale(rhs)
            }
        }
        impl Mul<$t> for f64 {
            type Output = AffineExpr;
            fn mul(self, rhs: $t) -> AffineExpr {
                AffineExpr::from(rhs).scale(self)
            }
        }
        impl Neg for $t {
            type Output = AffineExpr;
            fn neg(self) -> AffineExpr {
                AffineExpr::from(self).scale(-1.0)
            }
        }
    };
}
scalar_ops!(Var);
scalar_ops!(Param);

impl Mul<Var> for Param {
    type Output = AffineExpr;
    /// `θ · x` — a parameter times a decision variable is allowed (affine for fixed `θ`).
    fn mul(self, rhs: Var) -> AffineExpr {
        let mut e = AffineExpr::zero();
        e.add_term(Key { var: Some(rhs.0), params: vec![self.0] }, 1.0);
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_eval() {
        let x = Var(0);
        let y = Var(1);
        let t = Param(0);
        let e = x * 2.0 + y - 1.0 + t * y;
        assert_eq!(e.eval(&[1.0, 3.0], &[0.5]), 2.0 + 3.0 - 1.0 + 1.5);
        assert!(e.has_decision_vars() && e.has_params());
        assert_eq!(e.decision_vars(), vec![x, y]);
        let z = e.clone() - e;
        assert!(z.is_zero());
    }

    #[test]
    fn bilinear_rejected_param_products_allowed() {
        let x = AffineExpr::from(Var(0));
        let t = AffineExpr::from(Param(0)) + 1.0;
        assert!(matches!(x.try_mul(&x), Err(SosError::Malformed(_))));
        let p = x.try_mul(&t).unwrap().try_mul(&t).unwrap();
        // x (θ+1)^2 at θ = 2: 9 x
        assert_eq!(p.eval(&[1.0], &[2.0]), 9.0);
    }
}
