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

    /// Total degree `|α|`.
    pub fn degree(&self) -> u32 {
        self.0.iter().sum()
    }

    /// `z^α` at the point `z` (same length).
    pub fn eval(&self, z: &[f64]) -> f64 {
        self.0.iter().zip(z).filter(|(k, _)| **k > 0).map(|(&k, &x)| x.powi(k as i32)).product()
    }

    /// The product `z^α · z^β` (same length).
    pub fn mul(&self, other: &Monomial) -> Monomial {
        Monomial(self.0.iter().zip(&other.0).map(|(a, b)| a + b).collect())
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
