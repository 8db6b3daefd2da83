//! Dense decompositions with a bound on their work.
//!
//! nalgebra's `complex_eigenvalues`, `svd` and `symmetric_eigen` iterate until they converge,
//! and a few matrices never let them: the real Schur iteration can cycle (found on the
//! linearisation of a 12-state chain, where `funnel synth` then ran for minutes before any size
//! refusal). These call the same decompositions with an iteration cap and report a failure
//! instead; the caller names what it was computing.

use nalgebra::{Complex, DMatrix, DVector, Schur, SymmetricEigen, SVD};

/// The iteration cap of every decomposition here: far above what a well-conditioned matrix of
/// the sizes funnelgen handles needs (a few sweeps per eigenvalue), small enough to end in well
/// under a second.
pub const MAX_ITERATIONS: usize = 100_000;

/// The eigenvalues of a square matrix (real Schur form), or `None` when the matrix is not
/// finite or the iteration does not converge within [`MAX_ITERATIONS`].
///
/// Where the iteration cycles on `m` itself, it is run on `HmH` for a few Householder
/// reflections `H` (orthogonal and symmetric: the same eigenvalues, another path of the
/// iteration) before it gives up.
pub fn complex_eigenvalues(m: &DMatrix<f64>) -> Option<DVector<Complex<f64>>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let n = m.nrows();
    if let Some(s) = Schur::try_new(m.clone(), f64::EPSILON, MAX_ITERATIONS) {
        return Some(s.complex_eigenvalues());
    }
    for k in 1..=3u32 {
        // H = I − 2vvᵀ/|v|², v a fixed, irregular vector.
        let v = DVector::from_fn(n, |i, _| 1.0 + ((i as f64 + 1.0) * f64::from(k) * 0.618_033_988_7).fract());
        let h = DMatrix::identity(n, n) - (2.0 / v.norm_squared()) * &v * v.transpose();
        if let Some(s) = Schur::try_new(&h * m * &h, f64::EPSILON, MAX_ITERATIONS) {
            return Some(s.complex_eigenvalues());
        }
    }
    None
}

/// The singular value decomposition, or `None` (as [`complex_eigenvalues`]).
pub fn svd(m: &DMatrix<f64>, compute_u: bool, compute_v: bool) -> Option<SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    SVD::try_new(m.clone(), compute_u, compute_v, f64::EPSILON, MAX_ITERATIONS)
}

/// The eigen-decomposition of a symmetric matrix, or `None` (as [`complex_eigenvalues`]).
pub fn symmetric_eigen(m: &DMatrix<f64>) -> Option<SymmetricEigen<f64, nalgebra::Dyn>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    SymmetricEigen::try_new(m.clone(), f64::EPSILON, MAX_ITERATIONS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_rotation_and_refusal_of_non_finite_input() {
        // [[0, −2], [2, 0]] has eigenvalues ±2i.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
        let mut e: Vec<_> = complex_eigenvalues(&m).unwrap().iter().map(|c| (c.re, c.im)).collect();
        e.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert!(e[0].0.abs() < 1e-12 && (e[0].1 + 2.0).abs() < 1e-12, "{e:?}");
        assert!(e[1].0.abs() < 1e-12 && (e[1].1 - 2.0).abs() < 1e-12, "{e:?}");
        let bad = DMatrix::from_row_slice(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(complex_eigenvalues(&bad).is_none());
        assert!(svd(&bad, true, true).is_none());
        assert!(symmetric_eigen(&bad).is_none());
    }
}
