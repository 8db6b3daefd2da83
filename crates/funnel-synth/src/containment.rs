//! The funnel's tracking containment, `{V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}`, and `V̂ ≻ 0` in the errors,
//! for `V̂ = eᵀP(t, x_r)e`: the matrices `P(t, x_r) − E_ii/c_i²` and `P(t, x_r)` must be positive
//! definite at every clock and every reference state of the region.
//!
//! * `P` independent of `x_r`: `P(t) = P₀ + tP₁` is affine in `t`, so `λ_min` of each matrix is
//!   concave in `t` and its minimum over `[0, T]` is at an end; both ends are checked.
//! * `P(x_r)` (`degree_v_ref > 0`): the box of `V̂`'s reference states at the certified scale is
//!   cut into cells. On a cell every entry of `P` is enclosed rigorously
//!   ([`funnel_core::taylor::poly_range`]), and Rump's verified Cholesky test proves positive
//!   definite every symmetric matrix within the enclosures. A cell where the test fails is halved
//!   along its widest side, up to [`MAX_CELLS`] cells; the proof fails if a cell of that size
//!   still fails.
//!
//! [`quadratic_margins`] is the floating-point estimate of the same margins (the acceptance
//! test's "every margin positive" and the numbers the generator file records), on a grid of
//! reference states; [`quadratic_proved`] is the proof.
//!
//! A **quartic `V̂`** (`degree_v = 4`) has no matrix `P`: its conditions are polynomial
//! inequalities, proved by an SOS certificate of their own ([`quartic_checked`]),
//!
//! ```text
//! V̂ − e_i²/c_i²  SOS   ⇒  V̂ ≥ e_i²/c_i² everywhere, so {V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}
//! V̂              SOS   ⇒  V̂ ≥ m·|z(e)|² ≥ m·|e|² > 0 for e ≠ 0 (z ∋ the linear monomials)
//! ```
//!
//! over the monomials `z(e)` of degree 1 and 2, every Gram's smallest eigenvalue maximised, and
//! the rigorous check of [`funnel_sos::certificate`] deciding.

use super::problem::{Formulation, TIME};
use funnel_core::interval::NamedBox;
use funnel_core::{Interval as Enclosure, Polynomial, SosPoint, TimePolynomial};
use funnel_sos::certificate::cholesky::verify_pd;
use funnel_sos::certificate::interval::{div_up, mul_down, mul_up, sub_down, sub_up};
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::{MarginScope, SosProgram};
use funnel_sos::settings::SosSettings;
use nalgebra::DMatrix;

/// The most cells the proof cuts the reference box into.
pub const MAX_CELLS: usize = 4096;

/// Grid points per reference variable of [`quadratic_margins`].
const GRID: usize = 9;

/// The box of `V̂`'s reference states in `region` (at `t = 0`: `degree_v_ref > 0` has no
/// horizon); empty when `V̂` does not depend on the reference.
pub fn reference_box(f: &Formulation, region: &[(String, TimePolynomial, TimePolynomial)]) -> NamedBox {
    let mut b = NamedBox::new();
    for x in &f.vref_vars {
        if let Some((_, lo, hi)) = region.iter().find(|(n, _, _)| n == x) {
            b.set(x, Enclosure { lo: lo.eval(0.0), hi: hi.eval(0.0) });
        }
    }
    b
}

/// The matrices whose smallest eigenvalue is a margin, with their names: per tracked error
/// `P − E_ii/c_i²` (exact `c_i`), then `P`.
fn named_matrices(f: &Formulation, p: &DMatrix<f64>, at: &str) -> Vec<(String, DMatrix<f64>)> {
    let mut out = Vec::new();
    for (i, c) in f.tracking_radius.iter().enumerate() {
        if let Some(c) = c {
            let mut q = p.clone();
            q[(i, i)] -= 1.0 / (c * c);
            out.push((format!("tracking {}{at}", f.evars[i]), q));
        }
    }
    out.push((format!("P positive definite{at}"), p.clone()));
    out
}

/// Grid points of `bx`, `GRID` per variable (its corners included).
pub(crate) fn grid(bx: &NamedBox) -> Vec<Vec<(String, f64)>> {
    let mut points = vec![Vec::new()];
    for (name, iv) in bx.iter() {
        let mut next = Vec::new();
        for pt in &points {
            for k in 0..GRID {
                let x = iv.lo + (iv.hi - iv.lo) * k as f64 / (GRID - 1) as f64;
                let mut q: Vec<(String, f64)> = pt.clone();
                q.push((name.to_string(), x));
                next.push(q);
            }
        }
        points = next;
    }
    points
}

/// Margins of the tracking LMIs `P − E_ii/c_i² ⪰ 0` and of `P ≻ 0`: the smallest eigenvalue of
/// each matrix over the check times and, for `P(x_r)`, over a grid of the region's reference
/// states (an estimate between grid points; [`quadratic_proved`] is the proof).
pub fn quadratic_margins(
    f: &Formulation,
    v: &Polynomial,
    region: &[(String, TimePolynomial, TimePolynomial)],
) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::new();
    let points = grid(&reference_box(f, region));
    for t in f.check_times() {
        let at = if f.horizon.is_some() { format!(" (t = {t})") } else { String::new() };
        let vt = f.v_at(v, t);
        let mut worst: Vec<(String, f64)> = Vec::new();
        for pt in &points {
            let p = f.matrix_of(&f.v_at_reference(&vt, pt));
            for (k, (name, q)) in named_matrices(f, &p, &at).into_iter().enumerate() {
                let m = q.symmetric_eigenvalues().min();
                match worst.get_mut(k) {
                    Some((_, w)) => *w = w.min(m),
                    None => worst.push((name, m)),
                }
            }
        }
        out.extend(worst);
    }
    out
}

/// Enclosures `[lo, hi]` (row-major) of the entries of `P` over `cell` at clock `t`: `P_ik`
/// ([`Polynomial::quadratic_form_entries`]) is a polynomial in `t` and `V̂`'s reference states,
/// enclosed by [`funnel_core::taylor::poly_range`] with `t` a point. `None` if `V̂` has a term
/// not quadratic in `e` (the formulation makes none).
fn entry_enclosures(f: &Formulation, v: &Polynomial, t: f64, cell: &NamedBox) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = f.evars.len();
    let mut domain = cell.clone();
    domain.set(TIME, Enclosure::point(t));
    let p = v.quadratic_form_entries(&f.evars).ok()?;
    let (mut lo, mut hi) = (vec![0.0; n * n], vec![0.0; n * n]);
    for (i, row) in p.iter().enumerate() {
        for (k, entry) in row.iter().enumerate().skip(i) {
            let e = funnel_core::taylor::poly_range(entry, &domain).ok()?;
            for (a, b) in [(i, k), (k, i)] {
                lo[a * n + b] = e.lo;
                hi[a * n + b] = e.hi;
            }
        }
    }
    Some((lo, hi))
}

/// Proves positive definite every symmetric matrix within `[lo, hi]` (the lower ends as the
/// centre, the largest width as the radius), each tracking matrix `P − E_ii/c_i²` and `P`.
fn cell_proved(f: &Formulation, lo: &[f64], hi: &[f64]) -> bool {
    let n = f.evars.len();
    let proved = |lo: &[f64], hi: &[f64]| {
        let r = lo.iter().zip(hi).map(|(l, h)| sub_up(*h, *l)).fold(0.0, f64::max);
        verify_pd(lo, n, r).is_ok()
    };
    for (i, c) in f.tracking_radius.iter().enumerate() {
        if let Some(c) = c {
            // 1/c² ∈ [1/up(c²), 1/down(c²)], rounded outward.
            let (c2lo, c2hi) = (mul_down(*c, *c), mul_up(*c, *c));
            if c2lo.is_nan() || c2lo <= 0.0 {
                return false;
            }
            let inv_lo = (1.0 / c2hi).next_down();
            let inv_hi = div_up(1.0, c2lo);
            let (mut l, mut h) = (lo.to_vec(), hi.to_vec());
            l[i * n + i] = sub_down(lo[i * n + i], inv_hi);
            h[i * n + i] = sub_up(hi[i * n + i], inv_lo);
            if !proved(&l, &h) {
                return false;
            }
        }
    }
    proved(lo, hi)
}

/// `cell` halved along its widest side.
fn halves(cell: &NamedBox) -> Option<(NamedBox, NamedBox)> {
    let (name, iv) = cell.iter().max_by(|a, b| a.1.width().total_cmp(&b.1.width()))?;
    if iv.width() <= 0.0 {
        return None;
    }
    let mid = iv.mid();
    let (mut a, mut b) = (cell.clone(), cell.clone());
    a.set(name, Enclosure { lo: iv.lo, hi: mid });
    b.set(name, Enclosure { lo: mid, hi: iv.hi });
    Some((a, b))
}

/// Proves the tracking LMIs `P(t, x_r) − E_ii/c_i² ≻ 0` and `P(t, x_r) ≻ 0` at every check time
/// and, for `P(x_r)`, on the whole reference box of `region` (see the module doc): `V̂`'s
/// coefficients are exact `f64` numbers, every entry of `P` and `1/c_i²` is enclosed with
/// outward rounding, and Rump's verified Cholesky test
/// ([`funnel_sos::certificate::cholesky`]) decides.
///
/// A `V̂` with a term that is not quadratic in `e` (the formulation makes none) is not proved.
pub fn quadratic_proved(f: &Formulation, v: &Polynomial, region: &[(String, TimePolynomial, TimePolynomial)]) -> bool {
    let bx = reference_box(f, region);
    if bx.len() != f.vref_vars.len() {
        return false;
    }
    f.check_times().into_iter().all(|t| proved_on_cells(f, v, t, &bx, &|lo, hi| cell_proved(f, lo, hi)))
}

/// Whether `test` proves its matrices on the whole box `bx` at clock `t`: `test` gets the
/// enclosures `[lo, hi]` of `P`'s entries on a cell ([`entry_enclosures`]); a cell it does not
/// prove is halved along its widest side, up to [`MAX_CELLS`] cells.
pub(crate) fn proved_on_cells(
    f: &Formulation,
    v: &Polynomial,
    t: f64,
    bx: &NamedBox,
    test: &dyn Fn(&[f64], &[f64]) -> bool,
) -> bool {
    let mut cells = vec![bx.clone()];
    let mut count = 1;
    while let Some(cell) = cells.pop() {
        let Some((lo, hi)) = entry_enclosures(f, v, t, &cell) else { return false };
        if test(&lo, &hi) {
            continue;
        }
        if count >= MAX_CELLS {
            return false;
        }
        let Some((a, b)) = halves(&cell) else { return false };
        cells.push(a);
        cells.push(b);
        count += 1;
    }
    true
}

/// The containment's named margins, whether they are proved, and a quartic `V̂`'s certified
/// point ([`containment_checked`]).
pub type ContainmentCheck = (Vec<(String, f64)>, bool, Option<SosPoint>);

/// The containment margins of `V̂`, whether they are proved, and (for a quartic `V̂`) the point
/// of the SOS program that proves them: [`quadratic_margins`] and [`quadratic_proved`] for
/// `V̂ = eᵀP(t, x_r)e`, [`quartic_checked`] for a quartic `V̂`.
pub fn containment_checked(
    f: &Formulation,
    v: &Polynomial,
    region: &[(String, TimePolynomial, TimePolynomial)],
    settings: &SosSettings,
) -> crate::error::Result<ContainmentCheck> {
    if f.degree_v > 2 {
        quartic_checked(f, v, settings)
    } else {
        Ok((quadratic_margins(f, v, region), quadratic_proved(f, v, region), None))
    }
}

/// The SOS program of a quartic `V̂`'s tracking containment and positivity (the module doc),
/// with `V̂` as data: what [`quartic_checked`] solves and what a stored point of it is checked
/// against ([`crate::proof`]).
pub(crate) fn quartic_program(f: &Formulation, v: &Polynomial) -> crate::error::Result<SosProgram> {
    let ev: Vec<&str> = f.evars.iter().map(String::as_str).collect();
    // A V̂ without quartic terms (the LQR start) is certified over the linear monomials.
    let basis = f.error_sos_basis(v.degree());
    let v = AffinePolynomial::from(&v.with_vars(&f.evars)?);
    let mut prog = SosProgram::new();
    for (i, c) in f.tracking_radius.iter().enumerate() {
        if let Some(c) = c {
            let ei = Polynomial::var(&f.evars[i]);
            let q = &v - &AffinePolynomial::from(&(&(&ei * &ei) * (1.0 / (c * c))));
            prog.add_sos_with_basis(&format!("tracking {}", f.evars[i]), &q, &ev, &basis)?;
        }
    }
    prog.add_sos_with_basis("V positive definite", &v, &ev, &basis)?;
    // Maximise the smallest Gram eigenvalue (capped: the program is otherwise unbounded only
    // through it), so that the check sees a strictly feasible certificate.
    let margin = prog.new_variable("gram_margin");
    let cap = prog.new_parameter("gram_margin_cap", super::problem::MARGIN_CAP)?;
    prog.add_nonneg(margin)?;
    prog.add_le(margin, cap)?;
    prog.set_gram_margin(margin, MarginScope::All)?;
    prog.maximize(margin)?;
    Ok(prog)
}

/// The SOS certificates of a quartic `V̂`'s tracking containment and positivity (the module
/// doc): the margin `λ_min(Q) − N·max|residual|` of each, whether every one passed the
/// rigorous check, and the certified point. `V̂` is over the errors alone (a quartic `V̂` has
/// no `t` and no `x_r`).
pub fn quartic_checked(
    f: &Formulation,
    v: &Polynomial,
    settings: &SosSettings,
) -> crate::error::Result<ContainmentCheck> {
    let prog = quartic_program(f, v)?;
    let sol = match prog.solve(settings) {
        Ok(sol) => sol,
        // Infeasible (V̂ is not above e_i²/c_i² everywhere): not proved.
        Err(e) if e.info().is_some() => {
            return Ok((vec![("quartic containment".into(), f64::NEG_INFINITY)], false, None))
        }
        Err(e) => return Err(e.into()),
    };
    let margins: Vec<(String, f64)> = sol.certificate().sos.iter().map(|c| (c.name.clone(), c.margin)).collect();
    let proved = sol.certified() && margins.iter().all(|(_, m)| *m > 0.0);
    let point = SosPoint { layout: prog.layout_digest(), values: sol.values().to_vec() };
    Ok((margins, proved, Some(point)))
}
