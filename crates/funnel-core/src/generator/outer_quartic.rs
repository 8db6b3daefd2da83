//! The outer ellipse of a funnel whose `V̂(e)` has terms of degree 3 and 4 in the errors (a
//! quartic generator, `degree_v = 4`): one quadratic `eᵀP_lo e` with
//!
//! ```text
//! {e : V̂(e) ≤ β} ⊂ {e : eᵀP_lo e ≤ β},      P_lo = c·M,  M = V̂'s quadratic part.
//! ```
//!
//! The funnel lies in the tracking box `B` (its certificate proves `V̂ ≥ e_i²/c_i²`), so the
//! inclusion holds iff no point of `B` outside the ellipse is in the funnel. That is proved by
//! branch and bound in the coordinates `y = Lᵀe` (`M = LLᵀ`), where the funnel is nearly a ball
//! ([`Whitening`]): a box covering `LᵀB` is cut into cells, and a cell is done when its errors
//! miss `B`, lie inside the ellipse (`eᵀP_lo e ≤ β` on the whole cell) or outside the funnel
//! (`V̂ > β` on the whole cell), each decided by an interval enclosure with outward rounding (a
//! mean-value form, `S⁻¹ = L⁻ᵀ` itself enclosed); any other cell is halved along its widest
//! side. `c` starts from a sampled estimate of the tightest
//! value, `β / max_{V̂ ≤ β} eᵀMe` (the largest radius of the funnel along rays in the metric
//! `M`, a ray scanned out to `B`'s boundary so that a funnel that is not star-shaped is still
//! seen), backed off by a factor `1 + δ`; `δ` grows when the proof runs out of cells.

use super::FunnelGenerator;
use crate::error::{CoreError, Result};
use crate::interval::Interval;
use crate::polynomial::{CompiledPolynomial, Polynomial};
use nalgebra::{DMatrix, DVector};

/// The most cells one proof attempt cuts the tracking box into.
pub(super) const MAX_CELLS: usize = 200_000;

/// The back-offs `δ` tried, smallest first.
const BACK_OFFS: [f64; 5] = [1e-3, 4e-3, 1.6e-2, 6.4e-2, 0.25];

/// Points per ray of the sampled estimate.
const RAY_STEPS: usize = 64;

/// The most rays of the sampled estimate.
const MAX_RAYS: usize = 4_000;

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
    let whiten = Whitening::new(&ch.l().transpose());
    for delta in BACK_OFFS {
        let p = &m * (g.beta / (s * (1.0 + delta)));
        let q = Polynomial::quadratic_form(&g.error_vars, &p)?;
        if whiten.proved(&Terms::of(&v), &Terms::of(&q), &bx, g.beta) {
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

/// A polynomial's terms `(α, c_α)` over the errors, for interval evaluation.
struct Terms(Vec<(Vec<u32>, f64)>);

impl Terms {
    fn of(p: &Polynomial) -> Terms {
        Terms(p.terms().map(|(m, c)| (m.exponents().to_vec(), c)).collect())
    }

    /// `Σ c_α E^α` in interval arithmetic (outward rounding).
    fn range(&self, e: &[Interval]) -> Interval {
        self.0.iter().fold(Interval::point(0.0), |acc, (a, c)| acc + monomial(*c, a, e, None))
    }

    /// `∂/∂e_i Σ c_α e^α` over `E`, in interval arithmetic.
    fn derivative_range(&self, i: usize, e: &[Interval]) -> Interval {
        self.0
            .iter()
            .filter(|(a, _)| a[i] > 0)
            .fold(Interval::point(0.0), |acc, (a, c)| acc + monomial(*c, a, e, Some(i)))
    }
}

/// `c·E^α`, or with `Some(i)` its derivative `c·α_i·E^{α − e_i}`, in interval arithmetic.
fn monomial(c: f64, a: &[u32], e: &[Interval], d: Option<usize>) -> Interval {
    let mut t = match d {
        Some(i) => Interval::point(c).scale(a[i] as f64),
        None => Interval::point(c),
    };
    for (k, (&ak, ek)) in a.iter().zip(e).enumerate() {
        let p = if d == Some(k) { ak - 1 } else { ak };
        if p > 0 {
            t = t * ek.powi(p);
        }
    }
    t
}

/// The coordinates `y = S e` (`S = Lᵀ`, `M = LLᵀ` the quadratic part of `V̂`) in which the
/// funnel is nearly a ball: branch and bound runs there, since in `e` a needle-shaped funnel
/// (the pendulum's: axes 0.2 and 0.005) would need cells as thin as its short axis all along
/// its length. `S` is upper triangular and its entries are exact data; `S⁻¹` is only ever
/// enclosed, by interval back substitution, so every statement about `e = S⁻¹y` is rigorous.
struct Whitening {
    s: DMatrix<f64>,
    /// Enclosures of the entries of `S⁻¹`.
    s_inv: Vec<Vec<Interval>>,
}

impl Whitening {
    fn new(s: &DMatrix<f64>) -> Whitening {
        let n = s.nrows();
        // Column j of S⁻¹ solves S x = e_j, from the last row up.
        let columns: Vec<Vec<Interval>> = (0..n)
            .map(|j| {
                let mut x = vec![Interval::point(0.0); n];
                for i in (0..n).rev() {
                    let mut r = Interval::point(if i == j { 1.0 } else { 0.0 });
                    for k in i + 1..n {
                        r = r - x[k].scale(s[(i, k)]);
                    }
                    let d = s[(i, i)];
                    x[i] = r * Interval { lo: (1.0 / d).next_down(), hi: (1.0 / d).next_up() };
                }
                x
            })
            .collect();
        let s_inv = (0..n).map(|i| columns.iter().map(|c| c[i]).collect()).collect();
        Whitening { s: s.clone(), s_inv }
    }

    /// `S⁻¹Y` enclosed.
    fn errors(&self, y: &[Interval]) -> Vec<Interval> {
        (0..y.len()).map(|i| (0..y.len()).fold(Interval::point(0.0), |acc, j| acc + self.s_inv[i][j] * y[j])).collect()
    }

    /// An enclosure of `f(S⁻¹y)` over the cell `Y` by the mean-value form
    /// `f(S⁻¹m) + Σ_j (Σ_i (S⁻¹)_ij ∂_i f(E)) (Y_j − m_j)` (`m` the centre, `E ⊇ S⁻¹Y`),
    /// intersected with the direct enclosure `f(E)`.
    fn range(&self, f: &Terms, y: &[Interval], e: &[Interval]) -> Interval {
        let n = y.len();
        let m: Vec<Interval> = y.iter().map(|iv| Interval::point(iv.mid())).collect();
        let mut out = f.range(&self.errors(&m));
        let grad: Vec<Interval> = (0..n).map(|i| f.derivative_range(i, e)).collect();
        for j in 0..n {
            let gj = (0..n).fold(Interval::point(0.0), |acc, i| acc + self.s_inv[i][j] * grad[i]);
            out = out + gj * (y[j] - m[j]);
        }
        out.intersect(&f.range(e)).unwrap_or(out)
    }

    /// Whether branch and bound proves that every error of the box `B` outside the ellipse
    /// `{q ≤ β}` has `V̂ > β`: the cover `S·B` of `B` in `y` is cut into cells; a cell is done
    /// when its errors miss `B`, lie inside the ellipse (`q ≤ β` on it) or outside the funnel
    /// (`V̂ > β` on it).
    fn proved(&self, v: &Terms, q: &Terms, bx: &[Interval], beta: f64) -> bool {
        let n = bx.len();
        let cover: Vec<Interval> =
            (0..n).map(|i| (i..n).fold(Interval::point(0.0), |acc, k| acc + bx[k].scale(self.s[(i, k)]))).collect();
        let mut cells = vec![cover];
        let mut count = 1;
        while let Some(cell) = cells.pop() {
            let e = self.errors(&cell);
            if e.iter().zip(bx).any(|(ei, bi)| ei.intersect(bi).is_none())
                || self.range(q, &cell, &e).hi <= beta
                || self.range(v, &cell, &e).lo > beta
            {
                continue;
            }
            if count >= MAX_CELLS {
                return false;
            }
            let (i, iv) = cell.iter().enumerate().max_by(|a, b| a.1.width().total_cmp(&b.1.width())).expect("n ≥ 1");
            let mid = iv.mid();
            if !(iv.lo < mid && mid < iv.hi) {
                return false;
            }
            let (mut a, mut c) = (cell.clone(), cell.clone());
            a[i] = Interval { lo: iv.lo, hi: mid };
            c[i] = Interval { lo: mid, hi: iv.hi };
            cells.push(a);
            cells.push(c);
            count += 2;
        }
        true
    }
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
        // The proof is not vacuous: an ellipse 2 % smaller in level than the one proved is
        // refused (the funnel pokes out of it, by the grid's measure above).
        let v = g.v.with_vars(&g.error_vars).unwrap();
        let whiten = Whitening::new(&m.clone().cholesky().unwrap().l().transpose());
        let bx: Vec<Interval> = g.tracking_bounds.iter().map(|b| b.unwrap()).collect();
        let q = |k: f64| Terms::of(&Polynomial::quadratic_form(&g.error_vars, &(&p * k)).unwrap());
        assert!(whiten.proved(&Terms::of(&v), &q(1.0), &bx, g.beta));
        assert!(!whiten.proved(&Terms::of(&v), &q(1.02), &bx, g.beta));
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
