//! Linear time-invariant reference models `ẋ_r = A x_r + B u_r`, recognised from what the
//! system's reference dynamics compute, and their exact zero-order-hold discretisation.
//!
//! Recognition evaluates the compiled reference dynamics `f_r` at the origin (which must give
//! zero: no drift term) and at the unit vectors of `(x_r, u_r)`, which gives the columns of
//! `[A B]`, then confirms `f_r(x, u) = A x + B u` at random points of several scales to a
//! relative `1e-9`. A model that fails any of this is refused with the reason (the point and
//! the mismatch). Random points from a fixed seed: recognition is deterministic.
//!
//! Discretisation with the input held over a step `h`: `x_{k+1} = Φ x_k + Γ u_k` with
//! `Φ = e^{Ah}` and `Γ = ∫₀ʰ e^{As} ds B`, both read off the augmented exponential
//! `exp(h [[A, B], [0, 0]]) = [[Φ, Γ], [0, I]]`.

use funnel_core::System;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative tolerance of the linearity check.
pub const LINEARITY_TOL: f64 = 1e-9;

/// A linear time-invariant reference model `ẋ_r = A x_r + B u_r`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `A`, `n × n`.
    pub a: DMatrix<f64>,
    /// `B`, `n × m`.
    pub b: DMatrix<f64>,
}

/// The exact zero-order-hold discretisation of a [`LinearModel`] at step `h`.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretisation {
    /// The step `h`, seconds.
    pub h: f64,
    /// `Φ = e^{Ah}`.
    pub phi: DMatrix<f64>,
    /// `Γ = ∫₀ʰ e^{As} ds B`.
    pub gamma: DMatrix<f64>,
}

impl LinearModel {
    /// Recognises the system's reference model as linear, or says why it is not.
    pub fn detect(system: &System) -> Result<Self, String> {
        let n = system.n_states();
        let m = system.reference.inputs.len();
        let f = |x: &[f64], u: &[f64]| {
            let mut out = vec![0.0; n];
            system.f_ref(x, u, &mut out);
            out
        };
        let (x0, u0) = (vec![0.0; n], vec![0.0; m]);
        let f0 = f(&x0, &u0);
        if let Some((i, v)) = f0.iter().enumerate().find(|(_, v)| **v != 0.0) {
            return Err(format!(
                "the reference dynamics of `{}` are not linear: d{}/dt = {v} at the origin (a drift term)",
                system.name, system.reference.states[i]
            ));
        }
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        for j in 0..n {
            let mut x = x0.clone();
            x[j] = 1.0;
            a.set_column(j, &nalgebra::DVector::from_vec(f(&x, &u0)));
        }
        for j in 0..m {
            let mut u = u0.clone();
            u[j] = 1.0;
            b.set_column(j, &nalgebra::DVector::from_vec(f(&x0, &u)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(0x11ea7);
        for k in 0..64 {
            let scale = [0.1, 1.0, 3.0, 10.0][k % 4];
            let x: Vec<f64> = (0..n).map(|_| scale * rng.gen_range(-1.0..1.0)).collect();
            let u: Vec<f64> = (0..m).map(|_| scale * rng.gen_range(-1.0..1.0)).collect();
            let got = f(&x, &u);
            let lin = &a * nalgebra::DVector::from_column_slice(&x) + &b * nalgebra::DVector::from_column_slice(&u);
            let size = 1.0 + got.iter().chain(lin.iter()).fold(0.0f64, |s, v| s.max(v.abs()));
            if let Some(i) = (0..n).find(|&i| {
                let err = (got[i] - lin[i]).abs();
                err.is_nan() || err > LINEARITY_TOL * size
            }) {
                return Err(format!(
                    "the reference dynamics of `{}` are not linear: at x_r = {x:?}, u_r = {u:?}, d{}/dt = {} but A x_r + B u_r gives {}",
                    system.name, system.reference.states[i], got[i], lin[i]
                ));
            }
        }
        Ok(Self { a, b })
    }

    /// How far the reference can leave the chord between two samples `h` apart, per state:
    /// `m_i = (h²/8)·M_i` with `M_i = Σ_j |(A²)_ij| max|x_j| + Σ_j |(AB)_ij| max|u_j| ≥ |ẍ_i|`
    /// over the box `lo ≤ (x, u) ≤ hi` (`∞` where the box does not bound `ẍ_i`). A `C²`
    /// function with `|ẍ| ≤ M` deviates from the chord between its end values by at most
    /// `M s(h−s)/2 ≤ M h²/8`.
    pub fn chord_margins(&self, lo: &[f64], hi: &[f64], h: f64) -> Vec<f64> {
        let (n, m) = (self.n(), self.m());
        let a2 = &self.a * &self.a;
        let ab = &self.a * &self.b;
        (0..n)
            .map(|i| {
                let coef = (0..n).map(|j| a2[(i, j)]).chain((0..m).map(|j| ab[(i, j)]));
                let acc: f64 = coef
                    .zip(lo.iter().zip(hi))
                    .map(|(r, (l, u))| if r == 0.0 { 0.0 } else { r.abs() * l.abs().max(u.abs()) })
                    .sum();
                if acc.is_finite() {
                    h * h / 8.0 * acc
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }

    /// The exact zero-order-hold discretisation at step `h > 0`.
    pub fn discretise(&self, h: f64) -> Discretisation {
        let (n, m) = (self.n(), self.m());
        let mut aug = DMatrix::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(h * &self.a));
        aug.view_mut((0, n), (n, m)).copy_from(&(h * &self.b));
        let e = aug.exp();
        Discretisation { h, phi: e.view((0, 0), (n, n)).into_owned(), gamma: e.view((0, n), (n, m)).into_owned() }
    }
}

impl Discretisation {
    /// One step: `Φ x + Γ u`.
    pub fn step(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let n = self.phi.nrows();
        (0..n)
            .map(|i| {
                (0..n).map(|j| self.phi[(i, j)] * x[j]).sum::<f64>()
                    + (0..u.len()).map(|j| self.gamma[(i, j)] * u[j]).sum::<f64>()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pendulum_reference_is_a_double_integrator_discretised_exactly() {
        let sys = System::builtin("pendulum").unwrap();
        let lm = LinearModel::detect(&sys).unwrap();
        assert_eq!(lm.a, DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]));
        assert_eq!(lm.b, DMatrix::from_row_slice(2, 1, &[0.0, 1.0]));
        for h in [0.01, 0.05, 0.1, 0.37] {
            let d = lm.discretise(h);
            let phi = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
            let gamma = DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h]);
            assert!((&d.phi - phi).abs().max() <= 1e-14, "{h}: {}", d.phi);
            assert!((&d.gamma - gamma).abs().max() <= 1e-14, "{h}: {}", d.gamma);
        }
    }

    #[test]
    fn a_nonlinear_reference_is_refused_with_the_reason() {
        let sys = System::builtin("bicycle").unwrap();
        let e = LinearModel::detect(&sys).unwrap_err();
        assert!(e.contains("not linear") && e.contains("bicycle"), "{e}");
    }
}
