//! The search over the shape of `V̂ = eᵀPe` at a fixed region scale `p`, where the bilinear
//! alternation stalls.
//!
//! The V̂ step of the alternation keeps `λ` (the multiplier of `V̂ = 1`) fixed, and with it
//! the geometry of the level set it was computed for, so it moves `V̂` very little: the
//! alternation stalls near the LQR shape. Far better quadratics exist. This search scores a
//! shape by the K̂ step alone — `γ(P) = min γ` over `K̂`, `λ` and the multipliers with `V̂`
//! fixed, one SDP — and minimises `γ` over the shapes with a derivative-free method.
//!
//! A shape is `P(θ) = α · S exp(X(θ)) S`, with `S = P_c^{1/2}` the current best `P`, `X(θ)`
//! symmetric with the entries the sign symmetry allows (block-diagonal over parity classes),
//! `X₀₀ = 0` (the overall scale is not a shape), and `α` the smallest scale for which
//! `{eᵀPe ≤ 1}` fits the tracking box: `α = max_i (P⁻¹)_ii / c_i²`. So every candidate is
//! positive definite and meets the tracking requirement exactly; shapes with
//! `cond(P) > max_condition` are rejected (slivers fail the margin check). The minimiser is
//! Nelder–Mead with a budget of K̂-step solves, stopped as soon as `γ < −feasibility_tol`.

use super::problem::Formulation;
use funnel_core::Polynomial;
use nalgebra::DMatrix;

/// The shape parametrisation around a centre `P_c`.
pub struct ShapeSpace {
    root: DMatrix<f64>,
    /// The entries `(i, j)`, `i ≤ j`, of `X` that are parameters.
    entries: Vec<(usize, usize)>,
    radius: Vec<Option<f64>>,
    max_condition: f64,
    /// The box fit of the centre ([`ShapeSpace::box_fit`]).
    fit0: f64,
}

impl ShapeSpace {
    /// The space around `v` (`eᵀP_ce`, time-invariant); `None` if `P_c` is not positive
    /// definite or there is nothing to search (one error).
    pub fn new(f: &Formulation, v: &Polynomial, max_condition: f64) -> Option<ShapeSpace> {
        let p = f.matrix_of(v);
        let n = p.nrows();
        let eig = p.clone().symmetric_eigen();
        if n < 2 || eig.eigenvalues.iter().any(|&l| l <= 0.0 || !l.is_finite()) {
            return None;
        }
        let root =
            &eig.eigenvectors * DMatrix::from_diagonal(&eig.eigenvalues.map(f64::sqrt)) * eig.eigenvectors.transpose();
        let even = |i: usize, j: usize| {
            f.symmetry.as_ref().is_none_or(|s| {
                s.generators.iter().all(|g| g.flipped.contains(&f.evars[i]) == g.flipped.contains(&f.evars[j]))
            })
        };
        let entries = (0..n)
            .flat_map(|j| (0..=j).map(move |i| (i, j)))
            .filter(|&(i, j)| (i, j) != (0, 0) && even(i, j))
            .collect();
        let mut space = ShapeSpace { root, entries, radius: f.tracking_radius.clone(), max_condition, fit0: 1.0 };
        space.fit0 = space.box_fit(&p)?;
        Some(space)
    }

    /// The smallest `α` for which `{eᵀ(αP)e ≤ 1}` fits the tracking box (with the LQR start's
    /// back-off): `max_i (P⁻¹)_ii / c_i²`; `None` if `P` is singular.
    fn box_fit(&self, p: &DMatrix<f64>) -> Option<f64> {
        let pinv = p.clone().try_inverse()?;
        let alpha = self
            .radius
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.map(|c| pinv[(i, i)] / (c * (1.0 - 2e-3)).powi(2)))
            .fold(0.0, f64::max);
        Some(if alpha > 0.0 { alpha } else { 1.0 })
    }

    /// Number of shape parameters.
    pub fn dim(&self) -> usize {
        self.entries.len()
    }

    /// `P(θ)`, or `None` if it is too ill-conditioned.
    pub fn matrix(&self, theta: &[f64]) -> Option<DMatrix<f64>> {
        let n = self.root.nrows();
        let mut x = DMatrix::zeros(n, n);
        for (&(i, j), &t) in self.entries.iter().zip(theta) {
            x[(i, j)] = t;
            x[(j, i)] = t;
        }
        let e = x.symmetric_eigen();
        let expx = &e.eigenvectors * DMatrix::from_diagonal(&e.eigenvalues.map(f64::exp)) * e.eigenvectors.transpose();
        let p = &self.root * expx * &self.root;
        let p = 0.5 * (&p + p.transpose());
        // Scaled to fit the tracking box as tightly as the centre does (checked exactly
        // later), so that θ = 0 is the centre itself.
        let p = &p * (self.box_fit(&p)? / self.fit0);
        let l = p.clone().symmetric_eigen().eigenvalues;
        let cond = l.max() / l.min();
        (l.min() > 0.0 && cond <= self.max_condition).then_some(p)
    }
}

/// Nelder–Mead minimisation of `cost` from `x0` with initial steps `step`, at most `budget`
/// evaluations, stopping early once a value is below `target`, or after the initial simplex
/// when no vertex but `x0` is below `give_up` (the search is not beating what the caller
/// has).
/// Returns the best point and value. (Hand-written: a dozen lines with the early exit and the evaluation budget the
/// SDP-priced cost needs; `+∞` marks an infeasible point.)
pub(crate) fn nelder_mead(
    x0: &[f64],
    step: f64,
    budget: u32,
    target: f64,
    give_up: f64,
    cost: &mut dyn FnMut(&[f64]) -> f64,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut used = 0u32;
    let mut eval = |x: &[f64], used: &mut u32| {
        *used += 1;
        cost(x)
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let f0 = eval(x0, &mut used);
    simplex.push((x0.to_vec(), f0));
    for k in 0..n {
        if used >= budget || simplex[0].1 < target {
            break;
        }
        let mut x = x0.to_vec();
        x[k] += step;
        let fx = eval(&x, &mut used);
        simplex.push((x, fx));
    }
    let best = |s: &[(Vec<f64>, f64)]| s.iter().cloned().min_by(|a, b| a.1.total_cmp(&b.1)).expect("non-empty");
    if simplex.len() < n + 1 || simplex[1..].iter().all(|(_, f)| *f >= give_up) {
        return best(&simplex);
    }
    while used < budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if simplex[0].1 < target {
            break;
        }
        let centroid: Vec<f64> =
            (0..n).map(|k| simplex[..n].iter().map(|(x, _)| x[k]).sum::<f64>() / n as f64).collect();
        let toward =
            |a: f64| -> Vec<f64> { centroid.iter().zip(&simplex[n].0).map(|(c, w)| c + a * (c - w)).collect() };
        let xr = toward(1.0);
        let fr = eval(&xr, &mut used);
        if fr < simplex[0].1 && used < budget {
            let xe = toward(2.0);
            let fe = eval(&xe, &mut used);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else if used < budget {
            let xc = toward(if fr < simplex[n].1 { 0.5 } else { -0.5 });
            let fc = eval(&xc, &mut used);
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                // Shrink towards the best vertex.
                let x_best = simplex[0].0.clone();
                for v in simplex.iter_mut().skip(1) {
                    if used >= budget {
                        break;
                    }
                    let x: Vec<f64> = x_best.iter().zip(&v.0).map(|(b, x)| b + 0.5 * (x - b)).collect();
                    let fx = eval(&x, &mut used);
                    *v = (x, fx);
                }
            }
        }
    }
    best(&simplex)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_minimum_of_a_quadratic() {
        let mut f = |x: &[f64]| (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 0.5).powi(2);
        let (x, fx) = nelder_mead(&[0.0, 0.0], 0.3, 400, f64::NEG_INFINITY, f64::INFINITY, &mut f);
        assert!(fx < 1e-8, "{fx}");
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] + 0.5).abs() < 1e-3, "{x:?}");
    }

    #[test]
    fn nelder_mead_respects_budget_and_target() {
        let mut calls = 0;
        let mut f = |x: &[f64]| {
            calls += 1;
            x[0] * x[0] + x[1] * x[1] - 1.0
        };
        let (_, fx) = nelder_mead(&[0.5, 0.5], 0.2, 7, f64::NEG_INFINITY, f64::INFINITY, &mut f);
        assert!(fx.is_finite());
        assert!(calls <= 7, "{calls}");
        let mut calls2 = 0;
        let mut g = |x: &[f64]| {
            calls2 += 1;
            x[0] * x[0] + x[1] * x[1] - 1.0
        };
        let (_, fx) = nelder_mead(&[0.5, 0.5], 0.2, 1000, -0.2, f64::INFINITY, &mut g);
        assert!(fx < -0.2);
        assert!(calls2 < 1000);
    }

    #[test]
    fn infeasible_points_are_avoided() {
        // +∞ outside the unit disc; the minimum of x + y inside is at −(1, 1)/√2.
        let mut f = |x: &[f64]| if x[0] * x[0] + x[1] * x[1] > 1.0 { f64::INFINITY } else { x[0] + x[1] };
        let (x, fx) = nelder_mead(&[0.0, 0.0], 0.3, 300, f64::NEG_INFINITY, f64::INFINITY, &mut f);
        assert!(fx < -1.35 && fx >= -2f64.sqrt() - 1e-12, "{fx} at {x:?}");
    }
}
