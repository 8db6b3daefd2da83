//! A verified positive-definiteness test: a floating-point Cholesky decomposition with a proven
//! bound on its rounding errors (Rump's `isspd`).
//!
//! **The theorem.** S. M. Rump, *Verification of positive definiteness*, BIT Numerical
//! Mathematics 46 (2006) 433–452, Corollaries 2.4 and 2.7, in the form whose proof was checked
//! in Coq by P. Roux (*Formal proofs of rounding error bounds*, J. Automated Reasoning 57 (2016)
//! 135–156; ValidSDP, `theories/cholesky.v`, lemma `corollary_2_7_with_c_r_upper_bounds`):
//!
//! Let `A` be a symmetric `n×n` matrix of binary64 numbers with `A_ii ≥ 0`, `u = 2⁻⁵³` the unit
//! roundoff, `η = 2⁻¹⁰⁷⁴` the smallest subnormal (the bound's underflow unit; Flocq's `η` for
//! binary64 is `2⁻¹⁰⁷⁵`, so ours is larger and the bound only grows), and assume
//! `4(n+1)u < 1`. Let
//!
//! ```text
//! c ≥ (n+1)u / (1 − 2(n+1)u) · tr(A)  +  4ηn(2(n+1) + max_i A_ii)         (= γ_{n+1}/(1−γ_{n+1})·tr A + underflow)
//! ```
//!
//! and `r ≥ 0`. Let `Ã` be `A` with its diagonal replaced by floats `Ã_ii ≤ A_ii − c − n·r`.
//! If the floating-point Cholesky decomposition of `Ã` — `R_ij = fl((Ã_ij − Σ_{k<i} R_ki R_kj)
//! / R_ii)` for `i < j`, `R_jj = fl(√(Ã_jj − Σ_{k<j} R_kj²))`, each sum accumulated left to right
//! in round-to-nearest — runs to completion with every `R_jj > 0`, then **every** real matrix
//! `X` with `|X_ij − A_ij| ≤ r` for all `i, j` is positive definite.
//!
//! (With `r = 0` this is Corollary 2.4: `A` itself is positive definite. `γ_k = ku/(1 − ku)`;
//! `(n+1)u/(1 − 2(n+1)u) = γ_{n+1}/(1 − γ_{n+1}) = ½γ_{2(n+1)}`.)
//!
//! **The implementation** follows it to the letter: every entry is checked finite, `A` exactly
//! symmetric with a positive diagonal; `c` and the shift `c + n·r` are computed with upward
//! rounding ([`super::interval`]), `Ã_ii` with downward rounding, so that the inequalities
//! of the theorem hold for the exact reals; the decomposition is the one above, in plain
//! `f64` (round-to-nearest, no fused operations), and succeeds only if every pivot is finite
//! and positive. Overflow makes a pivot infinite or NaN and fails the test. We require
//! `n ≤ 2²⁰` (then `4(n+1)u < 1` by a wide margin and the constants below are exact or rounded
//! up explicitly).
//!
//! The test is one-sided: success proves positive definiteness; failure proves nothing (the
//! matrix may be positive definite with `λ_min` below about `c + n·r`, or badly scaled).

use super::interval::{add_up, div_up, mul_up, sub_down};
use std::fmt;

/// Largest order the test accepts.
pub const MAX_ORDER: usize = 1 << 20;

/// Why the verified test did not prove positive definiteness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PdFailure {
    /// An entry, the radius or a computed bound is NaN or infinite.
    NotFinite,
    /// The matrix is not exactly symmetric.
    NotSymmetric,
    /// A diagonal entry is `≤ 0` (then the matrix is not positive definite).
    NonPositiveDiagonal {
        /// Its index.
        index: usize,
    },
    /// The order exceeds [`MAX_ORDER`].
    TooLarge,
    /// The Cholesky decomposition of the shifted matrix met a pivot `≤ 0` (or not finite).
    CholeskyFailed {
        /// The index of that pivot.
        pivot: usize,
    },
}

impl fmt::Display for PdFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PdFailure::NotFinite => f.write_str("a NaN or infinite entry or bound"),
            PdFailure::NotSymmetric => f.write_str("the matrix is not symmetric"),
            PdFailure::NonPositiveDiagonal { index } => write!(f, "diagonal entry {index} is not positive"),
            PdFailure::TooLarge => write!(f, "order above {MAX_ORDER}"),
            PdFailure::CholeskyFailed { pivot } => {
                write!(f, "the Cholesky decomposition of the shifted matrix broke down at pivot {pivot}")
            }
        }
    }
}

/// An upper bound on Rump's constant `c` for a matrix of order `n` with diagonal `diag`
/// (`diag` finite, positive): `(n+1)u/(1 − 2(n+1)u)·tr + 4ηn(2(n+1) + max diag)`, rounded up.
pub(crate) fn rump_constant(diag: &[f64]) -> f64 {
    let n = diag.len();
    let u = f64::EPSILON / 2.0; // 2⁻⁵³
    let eta = f64::from_bits(1); // 2⁻¹⁰⁷⁴
    let k = (n + 1) as f64; // exact: n ≤ 2²⁰
                            // (n+1)u and 1 − 2(n+1)u are exact for n ≤ 2²⁰ (a power-of-two multiple of an integer,
                            // and a multiple of 2⁻⁵³ in [½, 1]); the quotient is rounded up.
    let g = div_up(k * u, 1.0 - 2.0 * k * u);
    let mut tr = 0.0;
    let mut max = 0.0f64;
    for &d in diag {
        tr = add_up(tr, d);
        max = max.max(d);
    }
    let under = mul_up(mul_up(4.0 * n as f64, eta), add_up(2.0 * k, max));
    add_up(mul_up(g, tr), under)
}

/// The diagonal shift `c + n·r` (rounded up) the test subtracts from a matrix with diagonal
/// `diag` for radius `r`.
pub(crate) fn shift_for(diag: &[f64], r: f64) -> f64 {
    add_up(rump_constant(diag), mul_up(diag.len() as f64, r))
}

/// Proves that every real `n×n` matrix `X` with `|X_ij − A_ij| ≤ r` is positive definite
/// (Rump's test, see the module doc). `a` is `A` in row-major order (`a.len() = n²`).
///
/// Returns the diagonal shift `c + n·r` it subtracted, or why the proof did not go through.
pub fn verify_pd(a: &[f64], n: usize, r: f64) -> Result<f64, PdFailure> {
    assert_eq!(a.len(), n * n, "verify_pd: {} entries for order {n}", a.len());
    if n > MAX_ORDER {
        return Err(PdFailure::TooLarge);
    }
    if !r.is_finite() || r < 0.0 || a.iter().any(|v| !v.is_finite()) {
        return Err(PdFailure::NotFinite);
    }
    for i in 0..n {
        for j in 0..i {
            if a[i * n + j] != a[j * n + i] {
                return Err(PdFailure::NotSymmetric);
            }
        }
    }
    let diag: Vec<f64> = (0..n).map(|i| a[i * n + i]).collect();
    if let Some(index) = diag.iter().position(|&d| d <= 0.0) {
        return Err(PdFailure::NonPositiveDiagonal { index });
    }
    let shift = shift_for(&diag, r);
    if !shift.is_finite() {
        return Err(PdFailure::NotFinite);
    }
    // The upper triangle of Ã (row-major, R overwrites it): Ã_ij = A_ij for i < j,
    // Ã_ii ≤ A_ii − shift.
    let mut rm = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            rm[i * n + j] = if i == j { sub_down(a[i * n + i], shift) } else { a[i * n + j] };
        }
    }
    cholesky_upper(&mut rm, n)?;
    Ok(shift)
}

/// The floating-point Cholesky decomposition `Ã = RᵀR` of the theorem, in place on the upper
/// triangle of `m` (row-major): column by column, `R_ij = fl((Ã_ij − Σ_{k<i} R_ki R_kj) / R_ii)`
/// for `i < j`, then `R_jj = fl(√(Ã_jj − Σ_{k<j} R_kj²))`, each sum left to right.
fn cholesky_upper(m: &mut [f64], n: usize) -> Result<(), PdFailure> {
    for j in 0..n {
        for i in 0..j {
            let mut s = m[i * n + j];
            for k in 0..i {
                s -= m[k * n + i] * m[k * n + j];
            }
            let v = s / m[i * n + i];
            if !v.is_finite() {
                return Err(PdFailure::CholeskyFailed { pivot: j });
            }
            m[i * n + j] = v;
        }
        let mut s = m[j * n + j];
        for k in 0..j {
            s -= m[k * n + j] * m[k * n + j];
        }
        if s.is_nan() || s <= 0.0 || s.is_infinite() {
            return Err(PdFailure::CholeskyFailed { pivot: j });
        }
        m[j * n + j] = s.sqrt();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_matches_the_formula() {
        // n = 3, diag (1, 2, 3): 4u/(1 − 8u)·6 + tiny.
        let c = rump_constant(&[1.0, 2.0, 3.0]);
        let u = f64::EPSILON / 2.0;
        let approx = 4.0 * u / (1.0 - 8.0 * u) * 6.0;
        assert!(c >= approx && c <= approx * (1.0 + 1e-14), "{c} vs {approx}");
    }

    #[test]
    fn identity_and_shift() {
        let n = 4;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 1.0;
        }
        let s = verify_pd(&a, n, 0.1).unwrap();
        assert!(s > 0.4 && s < 0.4 + 1e-14, "{s}");
        // λ_min = 1 < n·r = 1.2: not provable.
        assert!(matches!(verify_pd(&a, n, 0.3), Err(PdFailure::CholeskyFailed { .. })));
        assert_eq!(verify_pd(&[], 0, 0.0), Ok(0.0));
    }
}
