//! Continuous-time LQR: the algebraic Riccati equation and the optimal gain.
//!
//! For `ė = A e + B u` and cost `∫ eᵀQe + uᵀRu dt`, the stabilising solution `P = Pᵀ ⪰ 0` of
//!
//! ```text
//! AᵀP + PA − PBR⁻¹BᵀP + Q = 0
//! ```
//!
//! gives the optimal feedback `u = −K e`, `K = R⁻¹BᵀP`, and the Lyapunov function `V = eᵀPe`
//! that synthesis starts from (on the linearisation at the spec's `nominal` reference,
//! docs/GUIDE.md §3). It is computed by the matrix sign function of the
//! Hamiltonian `H = [A, −BR⁻¹Bᵀ; −Q, −Aᵀ]` (Newton iteration `Z ← ½(Z/c + cZ⁻¹)` with
//! determinant scaling `c`), then `P` from the stable invariant subspace:
//! `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` with `W = sign(H)`, solved in least squares.

use crate::error::{CoreError, Result};
use nalgebra::DMatrix;

/// The LQR solution.
#[derive(Clone, Debug)]
pub struct Lqr {
    /// The Riccati solution `P`.
    pub p: DMatrix<f64>,
    /// The gain `K = R⁻¹BᵀP` (`u = −K e`).
    pub k: DMatrix<f64>,
    /// Residual `‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_max` of the returned `P`.
    pub residual: f64,
}

/// Solves the continuous algebraic Riccati equation; fails if `(A, B)` is not stabilisable,
/// the dimensions disagree, `R` is not positive definite, or the iteration does not converge.
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr> {
    let n = a.nrows();
    let m = b.ncols();
    let dims_ok = a.ncols() == n && b.nrows() == n && q.shape() == (n, n) && r.shape() == (m, m);
    if !dims_ok {
        return Err(CoreError::Domain(format!(
            "LQR dimensions disagree: A {:?}, B {:?}, Q {:?}, R {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    if a.iter().chain(b.iter()).chain(q.iter()).chain(r.iter()).any(|x| !x.is_finite()) {
        return Err(CoreError::Domain("LQR data contains a non-finite number".into()));
    }
    let rinv =
        r.clone().cholesky().ok_or_else(|| CoreError::Domain("LQR: R is not positive definite".into()))?.inverse();
    let g = b * &rinv * b.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let zinv = z.clone().try_inverse().ok_or_else(|| {
            CoreError::Domain(
                "LQR: the Hamiltonian has eigenvalues on the imaginary axis; (A, B) may not be stabilisable".into(),
            )
        })?;
        // Determinant scaling speeds up convergence: c = |det Z|^(1/2n).
        let det = z.determinant().abs();
        let c = if det.is_finite() && det > 0.0 { det.powf(1.0 / (2 * n) as f64) } else { 1.0 };
        let next = 0.5 * (&z / c + &zinv * c);
        let change = (&next - &z).abs().max() / next.abs().max().max(1.0);
        z = next;
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(CoreError::Domain("LQR: the matrix sign iteration did not converge".into()));
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-z.view((n, 0), (n, n))));
    let p = crate::linalg::svd(&lhs, true, true)
        .ok_or_else(|| CoreError::Domain("LQR: the singular value decomposition did not converge".into()))?
        .solve(&rhs, 1e-12)
        .map_err(|e| CoreError::Domain(format!("LQR: least-squares solve failed: {e}")))?;
    let p = 0.5 * (&p + p.transpose());
    let residual = (a.transpose() * &p + &p * a - &p * &g * &p + q).abs().max();
    let scale = 1.0 + p.abs().max() * (a.abs().max() + g.abs().max() * p.abs().max()) + q.abs().max();
    if !residual.is_finite() || residual > 1e-8 * scale {
        return Err(CoreError::Domain(format!(
            "LQR: Riccati residual {residual:.3e} is too large; (A, B) may not be stabilisable"
        )));
    }
    let k = &rinv * b.transpose() * &p;
    Ok(Lqr { p, k, residual })
}

/// A mode of `ė = Ae + Bu` that no input moves and that does not decay by itself.
#[derive(Clone, Debug, PartialEq)]
pub struct UncontrollableMode {
    /// Its eigenvalue's real part (≥ 0: not stabilisable).
    pub growth: f64,
    /// Its eigenvalue's imaginary part.
    pub frequency: f64,
    /// A unit direction `w` of the uncontrollable subspace (a left vector: `wᵀe` is the
    /// combination of the states that no input reaches), for naming the states it involves.
    pub direction: Vec<f64>,
}

/// The modes of `(A, B)` that make it not stabilisable: the eigenvalues with real part
/// `≥ −tol` of `A` restricted to the uncontrollable subspace. That subspace is the left null
/// space `W` of the controllability matrix `[B, AB, …, Aⁿ⁻¹B]` (numerical rank by SVD,
/// relative `1e-9`); it is `A`-invariant from the left, `W A = F W`, `F = W A Wᵀ` for
/// orthonormal rows `W`, and the eigenvalues of `F` are the uncontrollable modes. Empty when
/// `(A, B)` is stabilisable (then [`lqr`] has a solution). Fails when `A` or `B` is not
/// finite or a decomposition does not converge ([`crate::linalg`]).
pub fn unstabilisable_modes(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> Result<Vec<UncontrollableMode>> {
    let n = a.nrows();
    let m = b.ncols();
    if n == 0 || a.ncols() != n || b.nrows() != n {
        return Ok(Vec::new());
    }
    let failed = |what: &str| {
        CoreError::Domain(format!(
            "the linearisation's controllability: the {what} of a {n}×{n} matrix did not converge in {} iterations",
            crate::linalg::MAX_ITERATIONS
        ))
    };
    let mut c = DMatrix::<f64>::zeros(n, n * m.max(1));
    let mut block = b.clone();
    for k in 0..n {
        if m > 0 {
            c.view_mut((0, k * m), (n, m)).copy_from(&block);
        }
        block = a * &block;
    }
    let svd = crate::linalg::symmetric_eigen(&(&c * c.transpose())).ok_or_else(|| failed("eigen-decomposition"))?;
    let top = svd.eigenvalues.iter().fold(0.0f64, |x, &v| x.max(v.abs()));
    let null: Vec<usize> = (0..n).filter(|&i| svd.eigenvalues[i].abs() <= 1e-18 * top.max(1e-300) || m == 0).collect();
    if null.is_empty() {
        return Ok(Vec::new());
    }
    let w = DMatrix::from_fn(null.len(), n, |r, j| svd.eigenvectors[(j, null[r])]);
    let f = &w * a * w.transpose();
    let mut out = Vec::new();
    let eig = crate::linalg::complex_eigenvalues(&f).ok_or_else(|| failed("Schur decomposition"))?;
    for l in eig.iter() {
        if l.re >= -tol {
            // A direction of the subspace for this mode: the row of W, rotated by the real
            // eigenvector of F where the mode is real; else the subspace's first row.
            let dir = if l.im.abs() <= tol {
                let shifted = &f - DMatrix::<f64>::identity(null.len(), null.len()) * l.re;
                let sv = crate::linalg::svd(&shifted.transpose(), false, true).ok_or_else(|| failed("SVD"))?;
                match sv.v_t {
                    Some(vt) => {
                        let k = sv.singular_values.imin();
                        let y = vt.row(k).transpose();
                        (w.transpose() * y).iter().copied().collect::<Vec<_>>()
                    }
                    None => w.row(0).iter().copied().collect(),
                }
            } else {
                w.row(0).iter().copied().collect()
            };
            let norm = dir.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
            out.push(UncontrollableMode {
                growth: l.re,
                frequency: l.im,
                direction: dir.iter().map(|x| x / norm).collect(),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_matches_the_closed_form() {
        // ẍ = u, Q = I, R = 1: P = [[√3, 1], [1, √3]], K = [1, √3].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let s = lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let r3 = 3f64.sqrt();
        assert!((s.p[(0, 0)] - r3).abs() < 1e-9 && (s.p[(0, 1)] - 1.0).abs() < 1e-9);
        assert!((s.p[(1, 1)] - r3).abs() < 1e-9);
        assert!((s.k[(0, 0)] - 1.0).abs() < 1e-9 && (s.k[(0, 1)] - r3).abs() < 1e-9);
    }

    #[test]
    fn unstable_plant_is_stabilised() {
        // Linearised pendulum error dynamics at the top: A = [[-0.2, 1], [1, 0]], B = [0; 1].
        let a = DMatrix::from_row_slice(2, 2, &[-0.2, 1.0, 1.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let s = lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let closed = &a - &b * &s.k;
        assert!(closed.complex_eigenvalues().iter().all(|l| l.re < 0.0));
        assert!(s.p.clone().cholesky().is_some(), "P is positive definite");
    }

    #[test]
    fn the_unstabilisable_modes_are_named_by_their_directions() {
        // ẋ₁ = x₁ not actuated, ẋ₂ = −x₂ + u: the mode +1 along x₁.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let modes = unstabilisable_modes(&a, &b, 1e-9).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes[0].growth - 1.0).abs() < 1e-9 && modes[0].direction[0].abs() > 0.999, "{modes:?}");
        // A stable uncontrollable mode is no obstacle: ẋ₁ = −x₁.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -1.0]);
        assert!(unstabilisable_modes(&a, &b, 1e-9).unwrap().is_empty());
        // A car at zero speed: e_cross' = v e_θ with v = 0, e_θ' = v u = 0: both marginal
        // modes unreachable by the steering; the speed is actuated.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
        let modes = unstabilisable_modes(&a, &b, 1e-9).unwrap();
        assert_eq!(modes.len(), 2);
        for m in &modes {
            assert!(m.direction[2].abs() < 1e-9, "{m:?}");
        }
        // Controllable pairs have none.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert!(unstabilisable_modes(&a, &b, 1e-9).unwrap().is_empty());
    }

    #[test]
    fn unstabilisable_pair_is_an_error() {
        // ẋ₁ = x₁ is unstable and not actuated.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).is_err());
        assert!(lqr(&a, &b, &DMatrix::identity(3, 3), &DMatrix::identity(1, 1)).is_err());
    }
}
