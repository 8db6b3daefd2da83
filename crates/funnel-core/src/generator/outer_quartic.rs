//! The outer ellipse of a funnel whose `V̂(e)` has terms of degree 3 and 4 in the errors (a
//! quartic generator, `degree_v = 4`): one quadratic `eᵀP_lo e` with
//!
//! ```text
//! {e : V̂(e) ≤ β} ⊂ {e : eᵀP_lo e ≤ β},      P_lo = c·M,  M = V̂'s quadratic part.
//! ```
//!
//! The funnel lies in the tracking box `B` (its certificate proves `V̂ ≥ e_i²/c_i²`), so the
//! inclusion holds iff no point of `B` outside the ellipse is in the funnel. That is proved by
//! branch and bound: `B` is cut into cells, and a cell is done when it lies inside the ellipse
//! (`eᵀP_lo e ≤ β` on the whole cell) or outside the funnel (`V̂ > β` on the whole cell), both
//! decided by rigorous enclosures ([`crate::taylor::poly_range`], outward rounding); any other
//! cell is halved along its widest side. `c` starts from a sampled estimate of the tightest
//! value, `β / max_{V̂ ≤ β} eᵀMe` (the largest radius of the funnel along rays in the metric
//! `M`, a ray scanned out to `B`'s boundary so that a funnel that is not star-shaped is still
//! seen), backed off by a factor `1 + δ`; `δ` grows when the proof runs out of cells.

use super::FunnelGenerator;
use crate::error::{CoreError, Result};
use crate::interval::{Interval, NamedBox};
use crate::polynomial::{CompiledPolynomial, Polynomial};
use nalgebra::{DMatrix, DVector};

/// The most cells one proof attempt cuts the tracking box into.
pub const MAX_CELLS: usize = 200_000;

/// The back-offs `δ` tried, smallest first.
const BACK_OFFS: [f64; 5] = [1e-3, 4e-3, 1.6e-2, 6.4e-2, 0.25];

/// Points per ray of the sampled estimate.
const RAY_STEPS: usize = 256;

/// The most rays of the sampled estimate.
const MAX_RAYS: usize = 20_000;

/// `P_lo` of the module doc for a generator whose `V̂` has degree 3 or 4 in the errors.
///
/// Errors when `V̂` depends on `t` or on a reference state, when an error has no finite
/// tracking bound (the funnel is then not known to lie in a box), when `V̂`'s quadratic part
/// is not positive definite, or when no back-off gives a proof within [`MAX_CELLS`] cells.
pub(super) fn quartic_outer(g: &FunnelGenerator) -> Result<DMatrix<f64>> {
    let bad = |m: String| Err(CoreError::Generator(m));
    if let Some(x) = g.v.used_vars().into_iter().find(|x| !g.error_vars.iter().any(|e| e == x)) {
        return bad(format!(
            "V̂ has terms of degree 3 or 4 in the errors and depends on `{x}` as well: no outer ellipse is computed"
        ));
    }
    let n = g.error_vars.len();
    let mut bx: Vec<Interval> = Vec::with_capacity(n);
    for (e, t) in g.error_vars.iter().zip(&g.tracking_bounds) {
        match t {
            Some(iv) if iv.lo.is_finite() && iv.hi.is_finite() && iv.lo < 0.0 && iv.hi > 0.0 => bx.push(*iv),
            _ => {
                return bad(format!(
                    "the outer ellipse of a quartic V̂ needs a finite tracking bound around 0 on every error; `{e}` has none"
                ))
            }
        }
    }
    let v = g.v.with_vars(&g.error_vars)?;
    let quadratic = Polynomial::from_terms(
        g.error_vars.clone(),
        v.terms().filter(|(m, _)| m.degree() == 2).map(|(m, c)| (m.exponents().to_vec(), c)),
    )?;
    let entries = quadratic.quadratic_form_entries(&g.error_vars).expect("only terms of degree 2");
    let m = DMatrix::from_fn(n, n, |i, k| entries[i][k].constant_term());
    let Some(ch) = m.clone().cholesky() else {
        return bad("V̂'s quadratic part is not positive definite: no outer ellipse of its shape".into());
    };
    let s = largest_radius(&v, &ch.l(), &bx, g.beta)?;
    if !(s.is_finite() && s > 0.0) {
        return bad(format!("the funnel's extent in V̂'s quadratic metric is {s}: no outer ellipse"));
    }
    for delta in BACK_OFFS {
        let p = &m * (g.beta / (s * (1.0 + delta)));
        if proved(&v, &p, &g.error_vars, &bx, g.beta)? {
            return Ok(p);
        }
    }
    bad(format!(
        "no outer ellipse of V̂'s quadratic shape was proved to hold the funnel within {MAX_CELLS} cells (back-off up to {})",
        BACK_OFFS[BACK_OFFS.len() - 1]
    ))
}

/// The sampled `max eᵀMe` over the funnel's points on rays `r·u`, `uᵀMu = 1` (`u = L⁻ᵀw` for
/// `w` on the unit sphere, `M = LLᵀ`), each scanned from 0 to the box's boundary.
fn largest_radius(v: &Polynomial, l: &DMatrix<f64>, bx: &[Interval], beta: f64) -> Result<f64> {
    let n = bx.len();
    let compiled = CompiledPolynomial::new(v, v.vars())?;
    let lt_inv = l.transpose().try_inverse().expect("a Cholesky factor is invertible");
    let mut best: f64 = 0.0;
    for w in sphere_points(n) {
        let u = &lt_inv * w;
        let r_max = (0..n)
            .filter(|&i| u[i] != 0.0)
            .map(|i| if u[i] > 0.0 { bx[i].hi / u[i] } else { bx[i].lo / u[i] })
            .fold(f64::INFINITY, f64::min);
        if !r_max.is_finite() {
            continue;
        }
        let at = |r: f64| compiled.eval((&u * r).as_slice());
        // The outermost sample in the funnel, then bisection to the boundary beyond it.
        let Some(k) = (0..=RAY_STEPS).rev().find(|&k| at(r_max * k as f64 / RAY_STEPS as f64) <= beta) else {
            continue;
        };
        let (mut lo, mut hi) =
            (r_max * k as f64 / RAY_STEPS as f64, r_max * (k + 1).min(RAY_STEPS) as f64 / RAY_STEPS as f64);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if at(mid) <= beta {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        best = best.max(lo * lo);
    }
    Ok(best)
}

/// Points on the unit sphere of `R^n`: the points of a grid on the cube's surface, normalised
/// (at most about [`MAX_RAYS`]).
fn sphere_points(n: usize) -> Vec<DVector<f64>> {
    if n == 1 {
        return vec![DVector::from_element(1, 1.0), DVector::from_element(1, -1.0)];
    }
    let faces = 2 * n;
    let per_face = MAX_RAYS / faces;
    let k = ((per_face as f64).powf(1.0 / (n - 1) as f64).floor() as usize).max(2);
    let mut out = Vec::new();
    for axis in 0..n {
        for sign in [-1.0, 1.0] {
            let mut idx = vec![0usize; n - 1];
            loop {
                let mut x = DVector::zeros(n);
                let mut j = 0;
                for (i, xi) in x.iter_mut().enumerate() {
                    if i == axis {
                        *xi = sign;
                    } else {
                        *xi = -1.0 + 2.0 * idx[j] as f64 / (k - 1) as f64;
                        j += 1;
                    }
                }
                let norm = x.norm();
                out.push(x / norm);
                let mut d = 0;
                while d < n - 1 {
                    idx[d] += 1;
                    if idx[d] < k {
                        break;
                    }
                    idx[d] = 0;
                    d += 1;
                }
                if d == n - 1 {
                    break;
                }
            }
        }
    }
    out
}

/// Whether branch and bound proves that every point of the box with `eᵀPe > β` has `V̂ > β`.
fn proved(v: &Polynomial, p: &DMatrix<f64>, vars: &[String], bx: &[Interval], beta: f64) -> Result<bool> {
    let q = Polynomial::quadratic_form(vars, p)?;
    let named = |cell: &[Interval]| {
        let mut b = NamedBox::new();
        for (x, iv) in vars.iter().zip(cell) {
            b.set(x, *iv);
        }
        b
    };
    let mut cells = vec![bx.to_vec()];
    let mut count = 1;
    while let Some(cell) = cells.pop() {
        let b = named(&cell);
        if crate::taylor::poly_range(&q, &b)?.hi <= beta || crate::taylor::poly_range(v, &b)?.lo > beta {
            continue;
        }
        if count >= MAX_CELLS {
            return Ok(false);
        }
        let (i, iv) = cell.iter().enumerate().max_by(|a, b| a.1.width().total_cmp(&b.1.width())).expect("n ≥ 1");
        let mid = iv.mid();
        if !(iv.lo < mid && mid < iv.hi) {
            return Ok(false);
        }
        let (mut a, mut c) = (cell.clone(), cell.clone());
        a[i] = Interval { lo: iv.lo, hi: mid };
        c[i] = Interval { lo: mid, hi: iv.hi };
        cells.push(a);
        cells.push(c);
        count += 2;
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> FunnelGenerator {
        let path = format!("{}/../../tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        FunnelGenerator::load(std::path::Path::new(&path)).unwrap()
    }

    /// The largest `eᵀPe/β` over the funnel's points on a grid of the tracking box (`None`
    /// if a funnel point of the grid lies outside the ellipse `{eᵀPe ≤ β}`).
    fn worst_over_grid(g: &FunnelGenerator, p: &DMatrix<f64>, k: usize) -> Option<f64> {
        let ev = g.evaluator().unwrap();
        let n = g.error_vars.len();
        let mut worst: f64 = 0.0;
        let mut idx = vec![0usize; n];
        loop {
            let e: Vec<f64> = (0..n)
                .map(|i| {
                    let b = g.tracking_bounds[i].unwrap();
                    b.lo + (b.hi - b.lo) * idx[i] as f64 / (k - 1) as f64
                })
                .collect();
            if ev.value(0.0, &e, &vec![0.0; g.ref_state_vars.len()]).unwrap() <= g.beta {
                let ed = DVector::from_column_slice(&e);
                let q = ed.dot(&(p * &ed)) / g.beta;
                if q > 1.0 {
                    return None;
                }
                worst = worst.max(q);
            }
            let mut d = 0;
            while d < n {
                idx[d] += 1;
                if idx[d] < k {
                    break;
                }
                idx[d] = 0;
                d += 1;
            }
            if d == n {
                return Some(worst);
            }
        }
    }

    #[test]
    fn the_outer_ellipse_of_a_quartic_funnel_holds_it_and_is_tight() {
        // V̂ = 95.6e² + 218e³ + 938e⁴ (synthesised with degree_v = 4): the funnel is the
        // interval between the two roots of V̂ = 1, not symmetric about 0.
        let g = fixture("quadratic_drift_quartic.json");
        let p = quartic_outer(&g).unwrap();
        let worst = worst_over_grid(&g, &p, 200_001).expect("a funnel point outside the outer ellipse");
        assert!(worst > 0.99, "the outer ellipse is loose: the funnel reaches only {worst} of it");
        // Through the evaluator: the projection is the outer ellipse, said to be inexact.
        let ev = g.evaluator().unwrap();
        assert!(!ev.projection_is_exact());
        let el = ev.project(0.0, &[0.0], &[0]).unwrap();
        assert!((el.shape[(0, 0)] - g.beta / p[(0, 0)]).abs() <= 1e-12 * el.shape[(0, 0)]);
    }

    #[test]
    fn a_two_dimensional_quartic_funnel_is_held_by_its_outer_ellipse() {
        // The pendulum's quadratic funnel with a quartic term that pinches it along e_θ.
        let mut g = fixture("pendulum_theta05.json");
        let e = Polynomial::var("e_theta");
        g.v = &g.v + &(&e.pow(4) * 2000.0);
        let p = quartic_outer(&g).unwrap();
        let worst = worst_over_grid(&g, &p, 801).expect("a funnel point outside the outer ellipse");
        assert!(worst > 0.95, "the outer ellipse is loose: the funnel reaches only {worst} of it");
        // P_lo = c·M with M the quadratic part: the quartic term only shrinks the funnel, so
        // the tight c is at least 1; the back-off that the proof needed keeps it within 1 %.
        let quad = fixture("pendulum_theta05.json").v.quadratic_form_entries(&g.error_vars).unwrap();
        let m = DMatrix::from_fn(2, 2, |i, k| quad[i][k].constant_term());
        let c = p[(0, 0)] / m[(0, 0)];
        assert!((&p - &m * c).abs().max() <= 1e-9 * p.abs().max());
        assert!(c >= 0.99, "c = {c}");
    }

    #[test]
    fn a_quartic_funnel_without_a_tracking_box_or_with_a_reference_term_is_refused() {
        let g = fixture("quadratic_drift_quartic.json");
        let mut open = g.clone();
        open.tracking_bounds[0] = None;
        let m = quartic_outer(&open).unwrap_err().to_string();
        assert!(m.contains("tracking bound") && m.contains("e_x"), "{m}");
        let mut coupled = g.clone();
        coupled.v = &coupled.v + &(&Polynomial::var("e_x").pow(4) * &Polynomial::var("x_r"));
        let m = quartic_outer(&coupled).unwrap_err().to_string();
        assert!(m.contains("x_r"), "{m}");
    }
}
