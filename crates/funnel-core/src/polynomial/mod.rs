//! Sparse multivariate polynomials over `f64` with named variables.
//!
//! A [`Polynomial`] is a finite sum `p(z) = Σ_α c_α z^α` over exponent vectors `α ∈ ℕⁿ`
//! ([`Monomial`]s), with `z = (z_1, …, z_n)` the polynomial's *variables*, each named by a string
//! (`"e_theta"`, `"theta_r"`, …). The variable list is part of the value: operations between two
//! polynomials first align them on the union of their variables (the left operand's order, then
//! the right operand's new names), so `x + y` and `y + x` are equal polynomials with different
//! variable orders. Equality ([`PartialEq`]) compares the mathematical polynomial, independent
//! of variable order and of listed-but-unused variables.
//!
//! Exact zero coefficients are never stored. [`Polynomial::prune`] also drops tiny ones.
//!
//! For repeated evaluation at many points use [`CompiledPolynomial`], which evaluates a
//! multivariate Horner scheme with no heap allocation.
//!
//! JSON (the form generator files and the Python bindings use; see `docs/GUIDE.md`):
//! `{"vars": ["x", "y"], "terms": [[[2, 0], 1.25], [[1, 1], -0.3]]}`.
//!
//! # Limits
//!
//! Exponents are `u32`. Every path that takes degrees from the user — parsed expressions
//! ([`crate::Expr::to_polynomial`], [`crate::Expr::to_taylor`]), JSON polynomials, Taylor
//! models, [`Polynomial::try_mul`], [`Polynomial::try_pow`] — refuses a total degree above
//! [`MAX_DEGREE`] and a product of more than [`MAX_PRODUCT_TERMS`] term pairs with a
//! [`CoreError::DegreeLimit`] or [`CoreError::ProductLimit`] naming the limit. The `*`
//! operator and [`Polynomial::pow`] are for internal algebra on polynomials already within the
//! limits; they never wrap around (a `u32` exponent overflow panics with a message instead).

mod compiled;
mod monomial;
mod ops;
mod serde_impl;

pub use compiled::CompiledPolynomial;
pub use monomial::{powu, Monomial};

/// Largest total degree of a polynomial built from user input (parsed dynamics, JSON files,
/// Taylor models, checked products and powers), and largest exponent the expression parser
/// accepts.
///
/// The synthesis needs far less: its programs have degree at most a few dozen (`V̂` of degree
/// 2, `K̂` up to 5, multipliers up to 4, Taylor orders up to 9), and a Gram matrix for a degree
/// `2d` condition in `n` variables has `C(n + d, n)` rows — already 561 for `d = 32` in two
/// variables — so nothing above 64 could be certified. The limit keeps every degree sum far
/// from `u32` overflow and refuses such inputs with a clear error instead.
pub const MAX_DEGREE: u32 = 64;

/// Largest number of term pairs `terms(a) · terms(b)` a checked product ([`Polynomial::try_mul`],
/// and so parsed expressions and Taylor models) forms: `2²² ≈ 4.2·10⁶`, about a second of work
/// and at most that many result terms. Dynamics products have at most thousands of pairs; the
/// limit refuses inputs such as `(a + b + c + d + e + f + g + 1)^64` (10¹⁰ terms) with an error
/// instead of exhausting time and memory.
pub const MAX_PRODUCT_TERMS: usize = 1 << 22;

use crate::error::{CoreError, Result};
use std::collections::BTreeMap;
use std::fmt;

/// A sparse multivariate polynomial with named variables and `f64` coefficients.
#[derive(Clone, Debug, Default)]
pub struct Polynomial {
    vars: Vec<String>,
    /// Exponent vectors have length `vars.len()`; coefficients are non-zero.
    terms: BTreeMap<Monomial, f64>,
}

impl Polynomial {
    /// The zero polynomial (no variables, no terms).
    pub fn zero() -> Self {
        Self::default()
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        let mut p = Self::zero();
        if c != 0.0 {
            p.terms.insert(Monomial::one(0), c);
        }
        p
    }

    /// The polynomial `z` for the variable named `name`.
    pub fn var(name: &str) -> Self {
        let mut terms = BTreeMap::new();
        terms.insert(Monomial::new(vec![1]), 1.0);
        Self { vars: vec![name.to_string()], terms }
    }

    /// The single term `c · Π z_i^{α_i}` over the named variables.
    ///
    /// Fails if a name repeats or the lengths differ.
    pub fn term(vars: &[&str], exponents: &[u32], c: f64) -> Result<Self> {
        Self::from_terms(vars.iter().map(|s| s.to_string()).collect(), [(exponents.to_vec(), c)])
    }

    /// The quadratic form `zᵀPz = Σ_i P_ii z_i² + Σ_{i<k} (P_ik + P_ki) z_i z_k` over `vars`
    /// (`P` square of their number; an asymmetric `P` is read by its symmetric part).
    pub fn quadratic_form<S: AsRef<str>>(vars: &[S], p: &nalgebra::DMatrix<f64>) -> Result<Self> {
        let n = vars.len();
        if p.nrows() != n || p.ncols() != n {
            return Err(CoreError::InvalidPolynomial(format!(
                "a {}×{} matrix for {n} variables",
                p.nrows(),
                p.ncols()
            )));
        }
        let mut terms = Vec::new();
        for i in 0..n {
            for k in i..n {
                let mut ex = vec![0u32; n];
                ex[i] += 1;
                ex[k] += 1;
                terms.push((ex, if i == k { p[(i, i)] } else { p[(i, k)] + p[(k, i)] }));
            }
        }
        Self::from_terms(vars.iter().map(|v| v.as_ref().to_string()).collect(), terms)
    }

    /// The entries `P_ik` of `self = Σ_{i,k} P_ik z_i z_k`, a quadratic form in `vars` whose
    /// coefficients are polynomials in the other variables: `P` symmetric, an off-diagonal
    /// term's coefficient halved (exact). With constant coefficients, the inverse of
    /// [`Self::quadratic_form`]. `Err(d)`: a term has degree `d ≠ 2` in `vars`.
    pub fn quadratic_form_entries<S: AsRef<str>>(&self, vars: &[S]) -> std::result::Result<Vec<Vec<Polynomial>>, u32> {
        let n = vars.len();
        let mut p = vec![vec![Polynomial::zero(); n]; n];
        for (ex, q) in self.coefficients_in(vars) {
            if q.is_zero() {
                continue;
            }
            let mut at = ex.iter().enumerate().flat_map(|(i, &a)| std::iter::repeat_n(i, a as usize));
            match (at.next(), at.next(), at.next()) {
                (Some(i), Some(k), None) if i == k => p[i][i] = q,
                (Some(i), Some(k), None) => {
                    let half = &q * 0.5;
                    p[i][k] = half.clone();
                    p[k][i] = half;
                }
                _ => return Err(ex.iter().sum()),
            }
        }
        Ok(p)
    }

    /// Builds a polynomial from a variable list and `(exponent vector, coefficient)` pairs.
    /// Repeated exponent vectors are summed; zero coefficients are dropped.
    ///
    /// Fails on duplicate variable names, an exponent vector of the wrong length, or a
    /// non-finite coefficient. Degrees are not limited here (internal algebra builds through
    /// it); reading JSON additionally refuses monomials of degree above [`MAX_DEGREE`].
    pub fn from_terms(vars: Vec<String>, terms: impl IntoIterator<Item = (Vec<u32>, f64)>) -> Result<Self> {
        check_unique(&vars)?;
        let mut p = Self { vars, terms: BTreeMap::new() };
        for (exps, c) in terms {
            if exps.len() != p.vars.len() {
                return Err(CoreError::InvalidPolynomial(format!(
                    "exponent vector {exps:?} has {} entries but there are {} variables",
                    exps.len(),
                    p.vars.len()
                )));
            }
            if !c.is_finite() {
                return Err(CoreError::InvalidPolynomial(format!(
                    "coefficient {c} of monomial {exps:?} is not finite"
                )));
            }
            p.add_term(Monomial::new(exps), c);
        }
        Ok(p)
    }

    /// The variable names, in the order exponent vectors use.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// Index of the variable `name`, if listed.
    pub fn var_index(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v == name)
    }

    /// The terms, in graded order (lowest total degree first).
    pub fn terms(&self) -> impl ExactSizeIterator<Item = (&Monomial, f64)> + '_ {
        self.terms.iter().map(|(m, c)| (m, *c))
    }

    /// Number of non-zero terms.
    pub fn num_terms(&self) -> usize {
        self.terms.len()
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The coefficient of the monomial with the given exponents (aligned with [`Self::vars`]).
    pub fn coefficient(&self, exponents: &[u32]) -> f64 {
        self.terms.get(&Monomial::new(exponents.to_vec())).copied().unwrap_or(0.0)
    }

    /// The coefficient of `Π name_i^{k_i}` given by `(name, power)` pairs; variables not
    /// mentioned have power 0. A name the polynomial does not list gives 0 unless its power is 0.
    pub fn coefficient_of(&self, powers: &[(&str, u32)]) -> f64 {
        let mut exps = vec![0u32; self.vars.len()];
        for &(name, k) in powers {
            match self.var_index(name) {
                // A power that overflows u32 is above every exponent a polynomial holds.
                Some(i) => match exps[i].checked_add(k) {
                    Some(e) => exps[i] = e,
                    None => return 0.0,
                },
                None if k == 0 => {}
                None => return 0.0,
            }
        }
        self.coefficient(&exps)
    }

    /// The constant term `p(0)`.
    pub fn constant_term(&self) -> f64 {
        self.terms.get(&Monomial::one(self.vars.len())).copied().unwrap_or(0.0)
    }

    /// Total degree (`0` for constants and for the zero polynomial); saturates at `u32::MAX`
    /// (see [`Monomial::degree`]).
    pub fn degree(&self) -> u32 {
        self.terms.keys().map(Monomial::degree).max().unwrap_or(0)
    }

    /// Degree in one variable (`0` if it does not occur).
    pub fn degree_in(&self, name: &str) -> u32 {
        match self.var_index(name) {
            Some(i) => self.terms.keys().map(|m| m.exponents()[i]).max().unwrap_or(0),
            None => 0,
        }
    }

    /// Total degree in a set of variables: `max_α Σ_{i ∈ set} α_i` (saturating at `u32::MAX`).
    pub fn degree_in_set(&self, names: &[&str]) -> u32 {
        let idx: Vec<usize> = names.iter().filter_map(|n| self.var_index(n)).collect();
        self.terms.keys().map(|m| idx.iter().fold(0u32, |d, &i| d.saturating_add(m.exponents()[i]))).max().unwrap_or(0)
    }

    /// Smallest total degree of a term (`0` for the zero polynomial).
    pub fn min_degree(&self) -> u32 {
        self.terms.keys().map(Monomial::degree).min().unwrap_or(0)
    }

    /// True if the variable occurs in some term.
    pub fn depends_on(&self, name: &str) -> bool {
        self.degree_in(name) > 0
    }

    /// The variables that occur in some term, in [`Self::vars`] order.
    pub fn used_vars(&self) -> Vec<&str> {
        (0..self.vars.len())
            .filter(|&i| self.terms.keys().any(|m| m.exponents()[i] > 0))
            .map(|i| self.vars[i].as_str())
            .collect()
    }

    /// Largest absolute coefficient (`0` for the zero polynomial).
    pub fn max_abs_coefficient(&self) -> f64 {
        self.terms.values().fold(0.0, |a, c| a.max(c.abs()))
    }

    /// [`Polynomial::approx_eq`] relative to the larger of their largest coefficients (and 1):
    /// `max |coefficient of self − other| ≤ rel · max(‖self‖∞, ‖other‖∞, 1)`.
    pub fn approx_eq_relative(&self, other: &Polynomial, rel: f64) -> bool {
        let scale = self.max_abs_coefficient().max(other.max_abs_coefficient()).max(1.0);
        self.approx_eq(other, rel * scale)
    }

    /// Drops terms with `|c| ≤ tol`.
    pub fn prune(&self, tol: f64) -> Self {
        let mut p = self.clone();
        p.terms.retain(|_, c| c.abs() > tol);
        p
    }

    /// Removes listed variables that occur in no term.
    pub fn without_unused_vars(&self) -> Self {
        let used: Vec<String> = self.used_vars().into_iter().map(String::from).collect();
        self.with_vars(&used).expect("used variables cover every term")
    }

    /// Re-expresses the polynomial over exactly the variables `names`, in that order.
    ///
    /// Fails with [`CoreError::MissingVariable`] if a variable that occurs is not in `names`,
    /// or [`CoreError::DuplicateVariable`] if `names` repeats one.
    pub fn with_vars<S: AsRef<str>>(&self, names: &[S]) -> Result<Self> {
        let names: Vec<String> = names.iter().map(|s| s.as_ref().to_string()).collect();
        check_unique(&names)?;
        let map = self.index_map(&names)?;
        let mut terms = BTreeMap::new();
        for (m, c) in &self.terms {
            let mut e = vec![0; names.len()];
            for (i, &k) in m.exponents().iter().enumerate() {
                if k > 0 {
                    e[map[i].expect("checked by index_map")] = k;
                }
            }
            terms.insert(Monomial::new(e), *c);
        }
        Ok(Self { vars: names, terms })
    }

    /// For each of our variables, its index in `names` (None only for unused variables).
    fn index_map(&self, names: &[String]) -> Result<Vec<Option<usize>>> {
        let used = self.used_vars();
        self.vars
            .iter()
            .map(|v| {
                let pos = names.iter().position(|n| n == v);
                if pos.is_none() && used.contains(&v.as_str()) {
                    Err(CoreError::MissingVariable(v.clone()))
                } else {
                    Ok(pos)
                }
            })
            .collect()
    }

    /// Evaluates at a point given in [`Self::vars`] order.
    ///
    /// # Panics
    /// Never on well-formed input; returns an error if `values.len() != self.vars().len()`.
    pub fn eval(&self, values: &[f64]) -> Result<f64> {
        if values.len() != self.vars.len() {
            return Err(CoreError::InvalidPolynomial(format!(
                "evaluation point has {} values for {} variables {:?}",
                values.len(),
                self.vars.len(),
                self.vars
            )));
        }
        Ok(self.terms.iter().map(|(m, c)| c * m.eval(values)).sum())
    }

    /// Evaluates with values given by name. Every variable that occurs needs a value;
    /// extra names are ignored.
    pub fn eval_named(&self, assignment: &[(&str, f64)]) -> Result<f64> {
        let mut vals = vec![0.0; self.vars.len()];
        let used = self.used_vars();
        for (i, v) in self.vars.iter().enumerate() {
            match assignment.iter().find(|(n, _)| n == v) {
                Some(&(_, x)) => vals[i] = x,
                None if used.contains(&v.as_str()) => return Err(CoreError::MissingVariable(v.clone())),
                None => {}
            }
        }
        self.eval(&vals)
    }

    /// The partial derivative `∂p/∂name` (zero if `name` does not occur).
    pub fn derivative(&self, name: &str) -> Self {
        let Some(i) = self.var_index(name) else {
            return Self { vars: self.vars.clone(), terms: BTreeMap::new() };
        };
        let mut out = Self { vars: self.vars.clone(), terms: BTreeMap::new() };
        for (m, c) in &self.terms {
            let k = m.exponents()[i];
            if k > 0 {
                let mut e = m.exponents().to_vec();
                e[i] -= 1;
                out.add_term(Monomial::new(e), c * k as f64);
            }
        }
        out
    }

    /// The gradient with respect to `names`, one partial derivative per name.
    pub fn gradient<S: AsRef<str>>(&self, names: &[S]) -> Vec<Self> {
        names.iter().map(|n| self.derivative(n.as_ref())).collect()
    }

    /// The product `self · other`, refused with [`CoreError::DegreeLimit`] if its degree
    /// `deg self + deg other` exceeds [`MAX_DEGREE`], or with [`CoreError::ProductLimit`] if it
    /// forms more than [`MAX_PRODUCT_TERMS`] term pairs. Otherwise equal to `self * other`.
    pub fn try_mul(&self, other: &Polynomial) -> Result<Self> {
        if self.is_zero() || other.is_zero() {
            return Ok(self * other);
        }
        let degree = u64::from(self.degree()) + u64::from(other.degree());
        if degree > u64::from(MAX_DEGREE) {
            return Err(CoreError::DegreeLimit {
                what: format!(
                    "the product of a polynomial of degree {} and one of degree {}",
                    self.degree(),
                    other.degree()
                ),
                degree,
                limit: MAX_DEGREE,
            });
        }
        check_pairs("a polynomial product", self.num_terms(), other.num_terms())?;
        Ok(self * other)
    }

    /// `p^n` like [`Self::pow`], refused with [`CoreError::DegreeLimit`] if `n · deg p`
    /// exceeds [`MAX_DEGREE`] (checked before any multiplication) or with
    /// [`CoreError::ProductLimit`] if a squaring forms more than [`MAX_PRODUCT_TERMS`] term
    /// pairs. Otherwise equal to `self.pow(n)`.
    pub fn try_pow(&self, n: u32) -> Result<Self> {
        let degree = u64::from(self.degree()) * u64::from(n);
        if degree > u64::from(MAX_DEGREE) {
            return Err(CoreError::DegreeLimit {
                what: format!("the power {n} of a polynomial of degree {}", self.degree()),
                degree,
                limit: MAX_DEGREE,
            });
        }
        // The same repeated squaring as `pow`, so valid powers are bit-identical. Every
        // intermediate degree is at most `n · deg p`.
        let mut result = Self::constant(1.0);
        let mut base = self.clone();
        let mut n = n;
        while n > 0 {
            if n & 1 == 1 {
                check_pairs("a polynomial power", result.num_terms(), base.num_terms())?;
                result = &result * &base;
            }
            n >>= 1;
            if n > 0 {
                check_pairs("a polynomial power", base.num_terms(), base.num_terms())?;
                base = &base * &base;
            }
        }
        Ok(result)
    }

    /// `p^n` by repeated squaring (`p^0 = 1`).
    ///
    /// For internal algebra within the limits; input-driven powers use [`Self::try_pow`].
    ///
    /// # Panics
    /// If an exponent of the result would overflow `u32` (see [`Monomial::mul`]).
    pub fn pow(&self, n: u32) -> Self {
        let mut result = Self::constant(1.0);
        let mut base = self.clone();
        let mut n = n;
        while n > 0 {
            if n & 1 == 1 {
                result = &result * &base;
            }
            n >>= 1;
            if n > 0 {
                base = &base * &base;
            }
        }
        result
    }

    /// Substitutes the polynomial `q` for the variable `name`: `p(…, q, …)`.
    pub fn substitute(&self, name: &str, q: &Polynomial) -> Self {
        self.compose(&[(name, q.clone())])
    }

    /// Simultaneous substitution `p(z)|_{z_i = q_i}` for the named variables; variables not
    /// named stay as they are. Powers of each `q_i` are computed once.
    pub fn compose(&self, substitutions: &[(&str, Polynomial)]) -> Self {
        // Index of the substitution for each of our variables.
        let sub_of: Vec<Option<usize>> =
            self.vars.iter().map(|v| substitutions.iter().position(|(n, _)| n == v)).collect();
        // Cache of powers q_i^k.
        let mut powers: Vec<Vec<Polynomial>> = substitutions.iter().map(|_| vec![Polynomial::constant(1.0)]).collect();
        let kept: Vec<String> =
            self.vars.iter().zip(&sub_of).filter(|(_, s)| s.is_none()).map(|(v, _)| v.clone()).collect();
        // Every term's product first, then their sum over one variable order: adding each
        // product to a sum over other variables would re-align the whole sum every time
        // (quadratic in its size). The order is the one those additions would give — ours
        // kept, then each product's new variables in turn — and each monomial's coefficient is
        // summed in the same order, so the result is the same to the last bit.
        let mut products = Vec::with_capacity(self.terms.len());
        let mut vars = kept.clone();
        for (m, c) in &self.terms {
            let mut kept_exps = Vec::with_capacity(kept.len());
            let mut factor = Polynomial::constant(*c);
            for (i, &k) in m.exponents().iter().enumerate() {
                match sub_of[i] {
                    None => kept_exps.push(k),
                    Some(s) if k > 0 => {
                        let cache = &mut powers[s];
                        while cache.len() <= k as usize {
                            let next = &cache[cache.len() - 1] * &substitutions[s].1;
                            cache.push(next);
                        }
                        factor = &factor * &cache[k as usize];
                    }
                    Some(_) => {}
                }
            }
            let mono = Polynomial { vars: kept.clone(), terms: single(kept_exps, 1.0) };
            let product = &mono * &factor;
            for v in &product.vars {
                if !vars.contains(v) {
                    vars.push(v.clone());
                }
            }
            products.push(product);
        }
        let mut out = Polynomial { vars, terms: BTreeMap::new() };
        for product in products {
            let aligned = product.with_vars(&out.vars).expect("the union covers every product");
            for (m, c) in aligned.terms {
                out.add_term(m, c);
            }
        }
        out
    }

    /// Applies `f` to every coefficient (terms mapped to zero are dropped).
    pub fn map_coefficients(&self, mut f: impl FnMut(&Monomial, f64) -> f64) -> Self {
        let mut out = Self { vars: self.vars.clone(), terms: BTreeMap::new() };
        for (m, c) in &self.terms {
            out.add_term(m.clone(), f(m, *c));
        }
        out
    }

    /// Keeps only the terms for which `keep` holds.
    pub fn filter_terms(&self, mut keep: impl FnMut(&Monomial, f64) -> bool) -> Self {
        let mut out = self.clone();
        out.terms.retain(|m, c| keep(m, *c));
        out
    }

    /// Splits `p` by its dependence on the variables `names`: returns pairs `(m, q_m)` with
    /// `p = Σ m · q_m`, `m` a monomial in `names` only (exponents aligned with `names`) and `q_m`
    /// free of `names`.
    pub fn coefficients_in<S: AsRef<str>>(&self, names: &[S]) -> Vec<(Vec<u32>, Polynomial)> {
        let idx: Vec<Option<usize>> = names.iter().map(|n| self.var_index(n.as_ref())).collect();
        let mut groups: BTreeMap<Monomial, Polynomial> = BTreeMap::new();
        for (m, c) in &self.terms {
            let outer: Vec<u32> = idx.iter().map(|i| i.map_or(0, |i| m.exponents()[i])).collect();
            let mut inner = m.exponents().to_vec();
            for i in idx.iter().flatten() {
                inner[*i] = 0;
            }
            let entry = groups
                .entry(Monomial::new(outer))
                .or_insert_with(|| Polynomial { vars: self.vars.clone(), terms: BTreeMap::new() });
            entry.add_term(Monomial::new(inner), *c);
        }
        groups.into_iter().map(|(m, q)| (m.into_exponents(), q)).collect()
    }

    /// Adds `c · z^m` in place (exponents aligned with our variables).
    pub(crate) fn add_term(&mut self, m: Monomial, c: f64) {
        accumulate(&mut self.terms, m, c);
    }

    /// Aligns two polynomials on the union of their variables (ours first).
    pub(crate) fn align(&self, other: &Polynomial) -> (Polynomial, Polynomial) {
        if self.vars == other.vars {
            return (self.clone(), other.clone());
        }
        let mut vars = self.vars.clone();
        for v in &other.vars {
            if !vars.contains(v) {
                vars.push(v.clone());
            }
        }
        (self.with_vars(&vars).expect("union covers"), other.with_vars(&vars).expect("union covers"))
    }
}

fn single(exps: Vec<u32>, c: f64) -> BTreeMap<Monomial, f64> {
    let mut t = BTreeMap::new();
    t.insert(Monomial::new(exps), c);
    t
}

/// Adds `c` to the entry `key` of a sparse map of non-zero numbers, removing the entry when the
/// sum is exactly zero (so the map never stores a zero, the invariant of [`Polynomial`]).
pub fn accumulate<K: Ord>(terms: &mut BTreeMap<K, f64>, key: K, c: f64) {
    if c == 0.0 {
        return;
    }
    match terms.entry(key) {
        std::collections::btree_map::Entry::Vacant(v) => {
            v.insert(c);
        }
        std::collections::btree_map::Entry::Occupied(mut o) => {
            let s = *o.get() + c;
            if s == 0.0 {
                o.remove();
            } else {
                *o.get_mut() = s;
            }
        }
    }
}

/// Refuses a product of `left · right` term pairs above [`MAX_PRODUCT_TERMS`].
fn check_pairs(what: &str, left: usize, right: usize) -> Result<()> {
    if left.saturating_mul(right) > MAX_PRODUCT_TERMS {
        return Err(CoreError::ProductLimit { what: what.to_string(), left, right, limit: MAX_PRODUCT_TERMS });
    }
    Ok(())
}

/// Fails with [`CoreError::DuplicateVariable`] naming the first name that repeats.
pub fn check_unique(vars: &[String]) -> Result<()> {
    for (i, v) in vars.iter().enumerate() {
        if vars[..i].contains(v) {
            return Err(CoreError::DuplicateVariable(v.clone()));
        }
    }
    Ok(())
}

impl PartialEq for Polynomial {
    fn eq(&self, other: &Self) -> bool {
        let (a, b) = self.align(other);
        a.terms == b.terms
    }
}

impl Polynomial {
    /// True if `self − other` has every coefficient within `tol` in absolute value.
    pub fn approx_eq(&self, other: &Polynomial, tol: f64) -> bool {
        (self - other).max_abs_coefficient() <= tol
    }
}

impl fmt::Display for Polynomial {
    /// Human-readable form, highest degree first: `1.25*x^2 - 0.3*x*y + 2`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        let prec = f.precision();
        for (k, (m, c)) in self.terms.iter().rev().enumerate() {
            let (sign, mag) = if *c < 0.0 { ("-", -c) } else { ("+", *c) };
            if k == 0 {
                if sign == "-" {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            let mono = m.display(&self.vars);
            let coef = match prec {
                Some(p) => format!("{mag:.p$}"),
                None => format!("{mag}"),
            };
            if mono.is_empty() {
                write!(f, "{coef}")?;
            } else if mag == 1.0 {
                write!(f, "{mono}")?;
            } else {
                write!(f, "{coef}*{mono}")?;
            }
        }
        Ok(())
    }
}

impl From<f64> for Polynomial {
    fn from(c: f64) -> Self {
        Polynomial::constant(c)
    }
}

#[cfg(test)]
mod tests;
