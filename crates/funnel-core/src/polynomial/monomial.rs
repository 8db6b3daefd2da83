//! Exponent vectors.

use std::cmp::Ordering;

/// An exponent vector `α ∈ ℕⁿ`, standing for `z^α = Π z_i^{α_i}` over a polynomial's variables.
///
/// Ordered *graded*: by total degree `|α| = Σ α_i` first, then lexicographically, so a
/// polynomial's terms iterate from the constant upwards.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Monomial(Vec<u32>);

impl Monomial {
    /// The monomial with the given exponents.
    pub fn new(exponents: Vec<u32>) -> Self {
        Monomial(exponents)
    }

    /// The constant monomial `1` over `n` variables.
    pub fn one(n: usize) -> Self {
        Monomial(vec![0; n])
    }

    /// The exponents.
    pub fn exponents(&self) -> &[u32] {
        &self.0
    }

    /// Consumes the monomial, returning its exponents.
    pub fn into_exponents(self) -> Vec<u32> {
        self.0
    }

    /// Total degree `|α|`, saturating at `u32::MAX` (only a hand-built exponent vector can get
    /// there: every checked path refuses degrees above [`super::MAX_DEGREE`]).
    pub fn degree(&self) -> u32 {
        self.0.iter().fold(0u32, |d, &k| d.saturating_add(k))
    }

    /// Total degree `|α|`, exact.
    pub fn degree_u64(&self) -> u64 {
        self.0.iter().map(|&k| u64::from(k)).sum()
    }

    /// `z^α` at the point `z` (same length).
    pub fn eval(&self, z: &[f64]) -> f64 {
        self.0.iter().zip(z).filter(|(k, _)| **k > 0).map(|(&k, &x)| powu(x, k)).product()
    }

    /// The product `z^α · z^β` (same length), or `None` if an exponent `α_i + β_i` does not fit
    /// in `u32`.
    pub fn checked_mul(&self, other: &Monomial) -> Option<Monomial> {
        let mut out = Vec::with_capacity(self.0.len());
        for (a, b) in self.0.iter().zip(&other.0) {
            out.push(a.checked_add(*b)?);
        }
        Some(Monomial(out))
    }

    /// The product `z^α · z^β` (same length).
    ///
    /// # Panics
    /// If an exponent `α_i + β_i` does not fit in `u32` (rather than wrapping around). Paths
    /// reachable from user input multiply through [`super::Polynomial::try_mul`], which refuses
    /// degrees above [`super::MAX_DEGREE`] long before that.
    pub fn mul(&self, other: &Monomial) -> Monomial {
        self.checked_mul(other).unwrap_or_else(|| {
            panic!(
                "monomial product {:?} · {:?} overflows the u32 exponents (the checked paths limit degrees to \
                 MAX_DEGREE = {})",
                self.0,
                other.0,
                super::MAX_DEGREE
            )
        })
    }

    /// `name1^k1*name2^k2` with the given variable names; empty for the constant monomial.
    pub fn display(&self, vars: &[String]) -> String {
        let mut parts = Vec::new();
        for (k, v) in self.0.iter().zip(vars) {
            match k {
                0 => {}
                1 => parts.push(v.clone()),
                _ => parts.push(format!("{v}^{k}")),
            }
        }
        parts.join("*")
    }
}

impl Ord for Monomial {
    fn cmp(&self, other: &Self) -> Ordering {
        self.degree().cmp(&other.degree()).then_with(|| self.0.cmp(&other.0))
    }
}

impl PartialOrd for Monomial {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// `x^k` for a `u32` exponent: `x.powi(k)` whenever `k` fits in `i32` (always for degrees up to
/// [`super::MAX_DEGREE`]), so results are bit-identical to `powi`; larger `k` (only from
/// hand-built exponents) goes through `powf` instead of wrapping to a negative `i32`.
#[inline]
pub fn powu(x: f64, k: u32) -> f64 {
    match i32::try_from(k) {
        Ok(k) => x.powi(k),
        Err(_) => x.powf(f64::from(k)),
    }
}
