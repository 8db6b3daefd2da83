//! Polynomials whose coefficients are affine expressions in the decision variables.
//!
//! An [`AffinePolynomial`] is `p(z) = Σ_α e_α · z^α` with `z` named indeterminates (the
//! polynomial's variables, as in [`funnel_core::Polynomial`]) and each `e_α` an
//! [`AffineExpr`]. Sums, differences, scaling and products with fixed
//! [`Polynomial`]s stay affine. The product of two affine polynomials is allowed only when one
//! of them has no decision variables (it may depend on parameters) — see
//! [`AffinePolynomial::try_mul`].

use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Param, Var};
use funnel_core::polynomial::{powu, MAX_DEGREE};
use funnel_core::{Monomial, Polynomial};
use std::collections::BTreeMap;
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

/// A polynomial in named indeterminates with [`AffineExpr`] coefficients.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AffinePolynomial {
    vars: Vec<String>,
    /// Exponent vectors aligned with `vars`; coefficients are never the zero expression.
    terms: BTreeMap<Monomial, AffineExpr>,
}

impl AffinePolynomial {
    /// The zero polynomial.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The constant polynomial `e` (an expression in decision variables and parameters).
    pub fn constant(e: impl Into<AffineExpr>) -> Self {
        let mut p = Self::zero();
        p.add_term(Monomial::one(0), e.into());
        p
    }

    /// Builds from a variable list and `(exponents, coefficient)` pairs (repeats are summed).
    ///
    /// Fails on duplicate variable names or exponent vectors of the wrong length.
    pub fn from_terms(vars: Vec<String>, terms: impl IntoIterator<Item = (Vec<u32>, AffineExpr)>) -> Result<Self> {
        funnel_core::polynomial::check_unique(&vars)?;
        let mut p = Self { vars, terms: BTreeMap::new() };
        for (e, c) in terms {
            if e.len() != p.vars.len() {
                return Err(SosError::Malformed(format!(
                    "exponent vector {e:?} has {} entries for {} variables {:?}",
                    e.len(),
                    p.vars.len(),
                    p.vars
                )));
            }
            p.add_term(Monomial::new(e), c);
        }
        Ok(p)
    }

    /// The indeterminates' names, in the order exponent vectors use.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// The terms `(α, e_α)` in graded order.
    pub fn terms(&self) -> impl ExactSizeIterator<Item = (&Monomial, &AffineExpr)> + '_ {
        self.terms.iter()
    }

    /// Number of structurally non-zero terms.
    pub fn num_terms(&self) -> usize {
        self.terms.len()
    }

    /// True if no term is structurally non-zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Total degree of the structural support (`0` for the zero polynomial).
    pub fn degree(&self) -> u32 {
        self.terms.keys().map(Monomial::degree).max().unwrap_or(0)
    }

    /// The coefficient of `z^α` (exponents aligned with [`Self::vars`]).
    pub fn coefficient(&self, exponents: &[u32]) -> AffineExpr {
        self.terms.get(&Monomial::new(exponents.to_vec())).cloned().unwrap_or_default()
    }

    /// True if some coefficient contains a decision variable.
    pub fn has_decision_vars(&self) -> bool {
        self.terms.values().any(AffineExpr::has_decision_vars)
    }

    /// The variables that occur in some term, in [`Self::vars`] order.
    pub fn used_vars(&self) -> Vec<String> {
        (0..self.vars.len())
            .filter(|&i| self.terms.keys().any(|m| m.exponents()[i] > 0))
            .map(|i| self.vars[i].clone())
            .collect()
    }

    /// Re-expresses over exactly the variables `names` (in that order).
    ///
    /// Fails if a variable that occurs is missing from `names`.
    pub fn with_vars<S: AsRef<str>>(&self, names: &[S]) -> Result<Self> {
        let names: Vec<String> = names.iter().map(|s| s.as_ref().to_string()).collect();
        let mut map = Vec::with_capacity(self.vars.len());
        for v in &self.vars {
            map.push(names.iter().position(|n| n == v));
        }
        let mut terms = BTreeMap::new();
        for (m, c) in &self.terms {
            let mut e = vec![0; names.len()];
            for (i, &k) in m.exponents().iter().enumerate() {
                if k > 0 {
                    match map[i] {
                        Some(j) => e[j] = k,
                        None => return Err(funnel_core::CoreError::MissingVariable(self.vars[i].clone()).into()),
                    }
                }
            }
            terms.insert(Monomial::new(e), c.clone());
        }
        Ok(Self { vars: names, terms })
    }

    /// Union of the variable lists (ours first, then `other`'s new names).
    fn union_vars(&self, other: &[String]) -> Vec<String> {
        let mut vars = self.vars.clone();
        for v in other {
            if !vars.contains(v) {
                vars.push(v.clone());
            }
        }
        vars
    }

    /// `self + c · other`.
    pub fn add_scaled(&self, other: &AffinePolynomial, c: f64) -> AffinePolynomial {
        let vars = self.union_vars(&other.vars);
        let mut a = self.with_vars(&vars).expect("union covers");
        let b = other.with_vars(&vars).expect("union covers");
        for (m, e) in b.terms {
            a.add_term(m, e.scale(c));
        }
        a
    }

    /// `c · self`.
    pub fn scale(&self, c: f64) -> AffinePolynomial {
        let mut out = Self { vars: self.vars.clone(), terms: BTreeMap::new() };
        for (m, e) in &self.terms {
            out.add_term(m.clone(), e.scale(c));
        }
        out
    }

    /// The product with a fixed polynomial, `self · q`.
    ///
    /// # Panics
    /// If an exponent would overflow `u32` ([`Monomial::mul`]); the programs this crate builds
    /// stay far below, and [`Self::try_mul`] refuses degrees above [`MAX_DEGREE`].
    pub fn mul_poly(&self, q: &Polynomial) -> AffinePolynomial {
        let vars = self.union_vars(q.vars());
        let a = self.with_vars(&vars).expect("union covers");
        let b = q.with_vars(&vars).expect("union covers");
        let mut out = Self { vars, terms: BTreeMap::new() };
        for (ma, ea) in &a.terms {
            for (mb, cb) in b.terms() {
                out.add_term(ma.mul(mb), ea.scale(cb));
            }
        }
        out
    }

    /// The product `self · other`, allowed when at most one of the two contains decision
    /// variables (e.g. a free multiplier times a parametrised `V̂`).
    ///
    /// Fails with [`SosError::Malformed`] for a bilinear product, and with
    /// [`funnel_core::CoreError::DegreeLimit`] if the product's degree `deg self + deg other`
    /// exceeds [`MAX_DEGREE`] (no SOS program of that degree could be solved, and the `u32`
    /// exponents stay far from overflow).
    pub fn try_mul(&self, other: &AffinePolynomial) -> Result<AffinePolynomial> {
        let degree = u64::from(self.degree()) + u64::from(other.degree());
        if !self.is_zero() && !other.is_zero() && degree > u64::from(MAX_DEGREE) {
            return Err(funnel_core::CoreError::DegreeLimit {
                what: format!("the product of affine polynomials of degree {} and {}", self.degree(), other.degree()),
                degree,
                limit: MAX_DEGREE,
            }
            .into());
        }
        if self.has_decision_vars() && other.has_decision_vars() {
            return Err(SosError::Malformed(
                "product of two polynomials that both have decision-variable coefficients is \
                 bilinear; fix one of them (a Polynomial or a parameter polynomial) and \
                 alternate"
                    .into(),
            ));
        }
        let vars = self.union_vars(&other.vars);
        let a = self.with_vars(&vars).expect("union covers");
        let b = other.with_vars(&vars).expect("union covers");
        let mut out = Self { vars, terms: BTreeMap::new() };
        for (ma, ea) in &a.terms {
            for (mb, eb) in &b.terms {
                out.add_term(ma.mul(mb), ea.try_mul(eb)?);
            }
        }
        Ok(out)
    }

    /// The partial derivative `∂p/∂name`.
    pub fn derivative(&self, name: &str) -> AffinePolynomial {
        let mut out = Self { vars: self.vars.clone(), terms: BTreeMap::new() };
        let Some(i) = self.vars.iter().position(|v| v == name) else {
            return out;
        };
        for (m, e) in &self.terms {
            let k = m.exponents()[i];
            if k > 0 {
                let mut ex = m.exponents().to_vec();
                ex[i] -= 1;
                out.add_term(Monomial::new(ex), e.scale(k as f64));
            }
        }
        out
    }

    /// The degree in the variable `name` (0 if it does not occur).
    pub fn degree_in(&self, name: &str) -> u32 {
        let Some(i) = self.vars.iter().position(|v| v == name) else { return 0 };
        self.terms.keys().map(|m| m.exponents()[i]).max().unwrap_or(0)
    }

    /// `p` with the variable `name` fixed to `value` (`p(…, name = value, …)`), over the
    /// remaining variables; itself if `name` is not a variable.
    pub fn substitute(&self, name: &str, value: f64) -> AffinePolynomial {
        let Some(i) = self.vars.iter().position(|v| v == name) else { return self.clone() };
        let mut vars = self.vars.clone();
        vars.remove(i);
        let mut out = Self { vars, terms: BTreeMap::new() };
        for (m, e) in &self.terms {
            let mut ex = m.exponents().to_vec();
            let k = ex.remove(i);
            out.add_term(Monomial::new(ex), e.scale(powu(value, k)));
        }
        out
    }

    /// The fixed polynomial obtained by evaluating every coefficient at decision-variable values
    /// `x` and parameter values `theta` (see [`AffineExpr::eval`]).
    pub fn eval_coefficients(&self, x: &[f64], theta: &[f64]) -> Polynomial {
        let terms: Vec<(Vec<u32>, f64)> = self
            .terms
            .iter()
            .map(|(m, e)| (m.exponents().to_vec(), e.eval(x, theta)))
            .filter(|(_, c)| c.is_finite())
            .collect();
        Polynomial::from_terms(self.vars.clone(), terms).expect("vars are unique and lengths match")
    }

    pub(crate) fn add_term(&mut self, m: Monomial, e: AffineExpr) {
        if e.is_zero() {
            return;
        }
        // Constants built with no variables get aligned lazily.
        let m = if m.exponents().len() != self.vars.len() {
            let mut ex = m.into_exponents();
            ex.resize(self.vars.len(), 0);
            Monomial::new(ex)
        } else {
            m
        };
        match self.terms.entry(m) {
            std::collections::btree_map::Entry::Vacant(v) => {
                v.insert(e);
            }
            std::collections::btree_map::Entry::Occupied(mut o) => {
                o.get_mut().add_scaled(&e, 1.0);
                if o.get().is_zero() {
                    o.remove();
                }
            }
        }
    }
}

impl fmt::Display for AffinePolynomial {
    /// `(2*x3 + 1)*z^2 + (x0)*z` — coefficients in parentheses.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        for (n, (m, e)) in self.terms.iter().rev().enumerate() {
            if n > 0 {
                write!(f, " + ")?;
            }
            let mono = m.display(&self.vars);
            if mono.is_empty() {
                write!(f, "({e})")?;
            } else {
                write!(f, "({e})*{mono}")?;
            }
        }
        Ok(())
    }
}

impl From<&Polynomial> for AffinePolynomial {
    fn from(p: &Polynomial) -> Self {
        let mut out = Self { vars: p.vars().to_vec(), terms: BTreeMap::new() };
        for (m, c) in p.terms() {
            out.add_term(m.clone(), AffineExpr::constant(c));
        }
        out
    }
}

impl From<Polynomial> for AffinePolynomial {
    fn from(p: Polynomial) -> Self {
        AffinePolynomial::from(&p)
    }
}

impl From<AffineExpr> for AffinePolynomial {
    fn from(e: AffineExpr) -> Self {
        AffinePolynomial::constant(e)
    }
}

impl From<Var> for AffinePolynomial {
    fn from(v: Var) -> Self {
        AffinePolynomial::constant(v)
    }
}

impl From<Param> for AffinePolynomial {
    fn from(p: Param) -> Self {
        AffinePolynomial::constant(p)
    }
}

impl From<f64> for AffinePolynomial {
    fn from(c: f64) -> Self {
        AffinePolynomial::constant(c)
    }
}

impl Add<&AffinePolynomial> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn add(self, rhs: &AffinePolynomial) -> AffinePolynomial {
        self.add_scaled(rhs, 1.0)
    }
}

impl Sub<&AffinePolynomial> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn sub(self, rhs: &AffinePolynomial) -> AffinePolynomial {
        self.add_scaled(rhs, -1.0)
    }
}

impl<T: Into<AffinePolynomial>> Add<T> for AffinePolynomial {
    type Output = AffinePolynomial;
    fn add(self, rhs: T) -> AffinePolynomial {
        self.add_scaled(&rhs.into(), 1.0)
    }
}

impl<T: Into<AffinePolynomial>> Sub<T> for AffinePolynomial {
    type Output = AffinePolynomial;
    fn sub(self, rhs: T) -> AffinePolynomial {
        self.add_scaled(&rhs.into(), -1.0)
    }
}

impl Add<&Polynomial> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn add(self, rhs: &Polynomial) -> AffinePolynomial {
        self.add_scaled(&rhs.into(), 1.0)
    }
}

impl Sub<&Polynomial> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn sub(self, rhs: &Polynomial) -> AffinePolynomial {
        self.add_scaled(&rhs.into(), -1.0)
    }
}

impl Mul<&Polynomial> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn mul(self, rhs: &Polynomial) -> AffinePolynomial {
        self.mul_poly(rhs)
    }
}

impl Mul<&Polynomial> for AffinePolynomial {
    type Output = AffinePolynomial;
    fn mul(self, rhs: &Polynomial) -> AffinePolynomial {
        self.mul_poly(rhs)
    }
}

impl Mul<&AffinePolynomial> for &Polynomial {
    type Output = AffinePolynomial;
    fn mul(self, rhs: &AffinePolynomial) -> AffinePolynomial {
        rhs.mul_poly(self)
    }
}

impl Mul<f64> for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn mul(self, rhs: f64) -> AffinePolynomial {
        self.scale(rhs)
    }
}

impl Mul<f64> for AffinePolynomial {
    type Output = AffinePolynomial;
    fn mul(self, rhs: f64) -> AffinePolynomial {
        self.scale(rhs)
    }
}

impl Neg for &AffinePolynomial {
    type Output = AffinePolynomial;
    fn neg(self) -> AffinePolynomial {
        self.scale(-1.0)
    }
}

impl Neg for AffinePolynomial {
    type Output = AffinePolynomial;
    fn neg(self) -> AffinePolynomial {
        self.scale(-1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_times_fixed() {
        let x = Polynomial::var("x");
        let a = AffinePolynomial::constant(Var(0)) + AffinePolynomial::from(&x).scale(2.0);
        let q = a.mul_poly(&(&x * &x));
        // (v + 2x) x^2 at v = 3
        let p = q.eval_coefficients(&[3.0], &[]);
        assert!(p.approx_eq(&(&(&x * &x) * 3.0 + &(&x.pow(3) * 2.0)), 0.0));
        assert!(a.try_mul(&a).is_err());
        let t = AffinePolynomial::constant(Param(0));
        let r = a.try_mul(&t).unwrap();
        assert!(r.eval_coefficients(&[1.0], &[2.0]).approx_eq(&(&(&x * 4.0) + 2.0), 0.0));
    }

    #[test]
    fn cancellation_removes_terms() {
        let a = AffinePolynomial::constant(Var(0));
        assert!((&a - &a).is_zero());
    }
}
