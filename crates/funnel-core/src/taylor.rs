//! Taylor models: a polynomial plus a rigorous remainder interval over a box.
//!
//! A [`TaylorModel`] `(p, I)` over a box `B` (a [`NamedBox`] of the variables) *encloses* a
//! function `f` when `f(z) − p(z) ∈ I` for every `z ∈ B`. Sums, products, polynomial functions,
//! `sin` and `cos` of Taylor models are again Taylor models, computed by [`TaylorContext`]:
//!
//! - `(p, I) ± (q, J) = (p ± q, I ± J)`;
//! - `(p, I)·(q, J) = (p q, R(p)·J + R(q)·I + I·J)` with `R(p)` a rigorous range enclosure of `p`
//!   over `B` ([`poly_range`]); terms above the optional `max_degree` are moved into the
//!   remainder by their range;
//! - `f(g)` for `f ∈ {sin, cos}` and `g = (p, I)`: with `G = R(p) + I`, `c = mid G`, `h = g − c`,
//!   `H = G − c`, the Taylor series to order `n` (the context's `degree`),
//!   `f(c + h) = Σ_{k≤n} f⁽ᵏ⁾(c)/k!·hᵏ + f⁽ⁿ⁺¹⁾(c)/(n+1)!·hⁿ⁺¹ + f⁽ⁿ⁺²⁾(ξ)/(n+2)!·hⁿ⁺²`
//!   (Lagrange form, `ξ` between `c` and `c + h`). The powers `hᵏ` are Taylor-model powers
//!   truncated at degree `n`; the last two terms are enclosed by
//!   `f⁽ⁿ⁺¹⁾(c)/(n+1)!·Hⁿ⁺¹ + F⁽ⁿ⁺²⁾(c + H)·Hⁿ⁺²/(n+2)!`, where `F⁽ⁿ⁺²⁾(c + H)` is an interval
//!   enclosure of `±sin`/`±cos` over `c + H` ([`Interval::sin`], [`Interval::cos`]). Carrying
//!   the exact `(n+1)`-th term makes the bound tight: for `sin` around `0` at odd `n` the
//!   `(n+1)`-th term vanishes and the remainder is `|H|ⁿ⁺²/(n+2)!`, the size of the true error.
//! - When `G` is unbounded or wider than `2π`, `sin`/`cos` fall back to the zero polynomial with
//!   remainder `[−1, 1]` (always a valid enclosure of `sin` and `cos`, whatever the argument);
//!   the same fallback is used whenever the series would be looser than it.
//!
//! Remainders are never sampled. Floating-point rounding of the coefficient arithmetic is
//! covered by a slack of `8(d+1)ε·Σ|c_α|·|B|^α` added to the remainder of every series and of
//! every product involving an inexact model (a standard bound on the accumulated rounding of
//! sums of `d`-fold products). Products of exact models are ordinary polynomial algebra and
//! stay exact.
//!
//! Degrees are checked: a product, a power or a series order whose degree would pass
//! [`MAX_DEGREE`] is refused with [`CoreError::DegreeLimit`], and a product of more than
//! [`crate::polynomial::MAX_PRODUCT_TERMS`] term pairs with [`CoreError::ProductLimit`].

use crate::error::{CoreError, Result};
use crate::interval::{Interval, NamedBox};
use crate::polynomial::{powu, Polynomial, MAX_DEGREE};
use std::fmt;

/// A polynomial `poly` and a remainder interval `remainder` enclosing a function over a box.
#[derive(Clone, Debug, PartialEq)]
pub struct TaylorModel {
    /// The polynomial part.
    pub poly: Polynomial,
    /// The remainder: `f(z) − poly(z) ∈ remainder` on the box.
    pub remainder: Interval,
}

impl TaylorModel {
    /// The exact model of a polynomial (zero remainder).
    pub fn exact(poly: Polynomial) -> Self {
        Self { poly, remainder: Interval::point(0.0) }
    }

    /// The exact constant `c`.
    pub fn constant(c: f64) -> Self {
        Self::exact(Polynomial::constant(c))
    }

    /// The exact model of the variable `name`.
    pub fn var(name: &str) -> Self {
        Self::exact(Polynomial::var(name))
    }

    /// True if the remainder is exactly zero (the model is a polynomial).
    pub fn is_exact(&self) -> bool {
        self.remainder.is_zero()
    }

    /// `self + other`.
    pub fn add(&self, other: &TaylorModel) -> TaylorModel {
        TaylorModel { poly: &self.poly + &other.poly, remainder: add_rem(self.remainder, other.remainder) }
    }

    /// `self − other`.
    pub fn sub(&self, other: &TaylorModel) -> TaylorModel {
        TaylorModel { poly: &self.poly - &other.poly, remainder: add_rem(self.remainder, -other.remainder) }
    }

    /// `−self`.
    pub fn neg(&self) -> TaylorModel {
        TaylorModel { poly: -&self.poly, remainder: -self.remainder }
    }

    /// `c · self`.
    pub fn scale(&self, c: f64) -> TaylorModel {
        let remainder = if self.is_exact() { self.remainder } else { self.remainder.scale(c) };
        TaylorModel { poly: &self.poly * c, remainder }
    }

    /// `self + c`.
    pub fn add_const(&self, c: f64) -> TaylorModel {
        TaylorModel { poly: &self.poly + c, remainder: self.remainder }
    }
}

/// Adds remainders, keeping exact zeros exact (no ulp widening of `[0, 0]`).
fn add_rem(a: Interval, b: Interval) -> Interval {
    if a.is_zero() {
        b
    } else if b.is_zero() {
        a
    } else {
        a + b
    }
}

impl fmt::Display for TaylorModel {
    /// `poly + [lo, hi]`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.poly, f)?;
        if !self.is_exact() {
            write!(f, " + [{:e}, {:e}]", self.remainder.lo, self.remainder.hi)?;
        }
        Ok(())
    }
}

/// Where and how Taylor models are built: the box, the series order, and an optional cap on
/// the degree of products.
#[derive(Clone, Debug)]
pub struct TaylorContext {
    /// The box every model is valid on. Variables whose range is needed must be in it.
    pub domain: NamedBox,
    /// Order `n` of the series of `sin` and `cos` (terms of `hᵏ` above degree `n` are truncated
    /// into the remainder).
    pub degree: u32,
    /// If set, products are truncated to this total degree (higher terms go to the remainder).
    /// `None` keeps products exact, so polynomial parts of dynamics are never approximated.
    pub max_degree: Option<u32>,
}

impl TaylorContext {
    /// A context over `domain` with series order `degree` and exact products.
    pub fn new(domain: NamedBox, degree: u32) -> Self {
        Self { domain, degree, max_degree: None }
    }

    /// A rigorous enclosure of `{p(z) : z ∈ domain}` (see [`poly_range`]).
    pub fn range(&self, p: &Polynomial) -> Result<Interval> {
        poly_range(p, &self.domain)
    }

    /// A rigorous enclosure of the values of the model: `range(poly) + remainder`.
    pub fn bound(&self, tm: &TaylorModel) -> Result<Interval> {
        Ok(add_rem(self.range(&tm.poly)?, tm.remainder))
    }

    /// Moves the terms of degree above `deg` into the remainder.
    pub fn truncate(&self, tm: &TaylorModel, deg: u32) -> Result<TaylorModel> {
        if tm.poly.degree() <= deg {
            return Ok(tm.clone());
        }
        let low = tm.poly.filter_terms(|m, _| m.degree() <= deg);
        let high = tm.poly.filter_terms(|m, _| m.degree() > deg);
        Ok(TaylorModel { poly: low, remainder: add_rem(tm.remainder, self.range(&high)?) })
    }

    /// The product `a · b` (remainder `R(a)·J + R(b)·I + I·J` plus rounding slack), truncated to
    /// `max_degree` if set. The untruncated product's degree must not pass [`MAX_DEGREE`]
    /// (see [`Polynomial::try_mul`]).
    pub fn mul(&self, a: &TaylorModel, b: &TaylorModel) -> Result<TaylorModel> {
        self.mul_trunc(a, b, self.max_degree)
    }

    fn mul_trunc(&self, a: &TaylorModel, b: &TaylorModel, deg: Option<u32>) -> Result<TaylorModel> {
        let poly = a.poly.try_mul(&b.poly)?;
        let mut rem = Interval::point(0.0);
        if !b.is_exact() {
            rem = add_rem(rem, self.range(&a.poly)? * b.remainder);
        }
        if !a.is_exact() {
            rem = add_rem(rem, self.range(&b.poly)? * a.remainder);
        }
        if !a.is_exact() && !b.is_exact() {
            rem = add_rem(rem, a.remainder * b.remainder);
        }
        let mut out = TaylorModel { poly, remainder: rem };
        // Products of exact models are plain polynomial algebra (exact models stay exact, so
        // polynomial dynamics are never approximated); products involving a remainder get the
        // rounding slack.
        if (!a.is_exact() || !b.is_exact()) && a.poly.degree() > 0 && b.poly.degree() > 0 {
            out.remainder = add_rem(out.remainder, Interval::symmetric(self.rounding_slack(&out.poly)?));
        }
        match deg {
            Some(d) => self.truncate(&out, d),
            None => Ok(out),
        }
    }

    /// `aⁿ` by repeated multiplication (`a⁰ = 1`). Refused with [`CoreError::DegreeLimit`] if
    /// `n` or `n · deg a` passes [`MAX_DEGREE`] (the exponent itself is bounded too: it is the
    /// number of products formed).
    pub fn pow(&self, a: &TaylorModel, n: u32) -> Result<TaylorModel> {
        self.pow_trunc(a, n, self.max_degree)
    }

    fn pow_trunc(&self, a: &TaylorModel, n: u32, deg: Option<u32>) -> Result<TaylorModel> {
        let degree = u64::from(a.poly.degree()) * u64::from(n);
        if n > MAX_DEGREE || degree > u64::from(MAX_DEGREE) {
            return Err(CoreError::DegreeLimit {
                what: format!("the power {n} of a Taylor model of degree {}", a.poly.degree()),
                degree: degree.max(u64::from(n)),
                limit: MAX_DEGREE,
            });
        }
        let mut out = TaylorModel::constant(1.0);
        for _ in 0..n {
            out = self.mul_trunc(&out, a, deg)?;
        }
        Ok(out)
    }

    /// The polynomial function `p(a_1, …, a_k)` of Taylor-model arguments `(name_i, a_i)`;
    /// variables of `p` not named keep their identity (exact).
    pub fn compose(&self, p: &Polynomial, args: &[(&str, TaylorModel)]) -> Result<TaylorModel> {
        let vars = p.vars().to_vec();
        let models: Vec<TaylorModel> = vars
            .iter()
            .map(|v| match args.iter().find(|(n, _)| n == v) {
                Some((_, tm)) => tm.clone(),
                None => TaylorModel::var(v),
            })
            .collect();
        // Cache of powers per variable.
        let mut powers: Vec<Vec<TaylorModel>> = vec![vec![TaylorModel::constant(1.0)]; vars.len()];
        let mut out = TaylorModel::constant(0.0);
        for (m, c) in p.terms() {
            let mut term = TaylorModel::constant(c);
            for (i, &k) in m.exponents().iter().enumerate() {
                if k == 0 {
                    continue;
                }
                while powers[i].len() <= k as usize {
                    let next = self.mul(powers[i].last().expect("non-empty"), &models[i])?;
                    powers[i].push(next);
                }
                term = self.mul(&term, &powers[i][k as usize])?;
            }
            out = out.add(&term);
        }
        Ok(out)
    }

    /// `sin(a)` (see the module documentation for the remainder).
    pub fn sin(&self, a: &TaylorModel) -> Result<TaylorModel> {
        self.trig(a, 0)
    }

    /// `cos(a)`; `cos x = sin(x + π/2)`, computed with the derivative cycle shifted by one.
    pub fn cos(&self, a: &TaylorModel) -> Result<TaylorModel> {
        self.trig(a, 1)
    }

    /// `f⁽ᵏ⁾` of `sin` is `sin(x + kπ/2)`; `shift = 0` is sin, `shift = 1` is cos.
    ///
    /// The series order [`Self::degree`] must not pass [`MAX_DEGREE`] ([`CoreError::DegreeLimit`]).
    fn trig(&self, a: &TaylorModel, shift: u32) -> Result<TaylorModel> {
        if self.degree > MAX_DEGREE {
            return Err(CoreError::DegreeLimit {
                what: format!("the Taylor order {} of sin/cos", self.degree),
                degree: u64::from(self.degree),
                limit: MAX_DEGREE,
            });
        }
        let deriv = |k: u32, x: f64| -> f64 {
            match (k + shift) % 4 {
                0 => x.sin(),
                1 => x.cos(),
                2 => -x.sin(),
                _ => -x.cos(),
            }
        };
        let deriv_iv = |k: u32, x: Interval| -> Interval {
            match (k + shift) % 4 {
                0 => x.sin(),
                1 => x.cos(),
                2 => -x.sin(),
                _ => -x.cos(),
            }
        };
        if a.is_exact() && a.poly.degree() == 0 {
            return Ok(TaylorModel::constant(deriv(0, a.poly.constant_term())));
        }
        let fallback = TaylorModel { poly: Polynomial::zero(), remainder: Interval::new(-1.0, 1.0) };
        let g = self.bound(a)?;
        if !g.lo.is_finite() || !g.hi.is_finite() || g.width() > 2.0 * std::f64::consts::PI {
            return Ok(fallback);
        }
        let c = g.mid();
        let h = a.add_const(-c);
        let hh = g - Interval::point(c);
        let n = self.degree;
        let mut out = TaylorModel::constant(deriv(0, c));
        let mut hk = TaylorModel::constant(1.0);
        let mut fact = 1.0f64;
        for k in 1..=n {
            hk = self.mul_trunc(&hk, &h, Some(n))?;
            fact *= k as f64;
            let coef = deriv(k, c) / fact;
            if coef != 0.0 {
                out = out.add(&hk.scale(coef));
            }
        }
        // Lagrange remainder, with the (n+1)-th term carried exactly.
        let f1 = (n + 1) as f64;
        let f2 = (n + 2) as f64;
        let a1 = deriv(n + 1, c) / (fact * f1);
        let t1 = hh.powi(n + 1).scale(a1);
        let d2 = deriv_iv(n + 2, Interval::point(c) + hh);
        let t2 = (d2 * hh.powi(n + 2)).scale(1.0 / (fact * f1 * f2));
        out.remainder = add_rem(out.remainder, t1 + t2);
        out.remainder = add_rem(out.remainder, Interval::symmetric(self.rounding_slack(&out.poly)?));
        if !out.remainder.lo.is_finite() || !out.remainder.hi.is_finite() || out.remainder.width() >= 2.0 {
            return Ok(fallback);
        }
        Ok(out)
    }

    /// `8(d+1)ε·Σ_α |c_α| Π |z_i|max^{α_i}`: a bound on the rounding of the coefficients.
    fn rounding_slack(&self, p: &Polynomial) -> Result<f64> {
        let mags = magnitudes(p, &self.domain)?;
        let mut total = 0.0;
        for (m, c) in p.terms() {
            let mut t = c.abs();
            for (i, &k) in m.exponents().iter().enumerate() {
                if k > 0 {
                    t *= powu(mags[i], k);
                }
            }
            total += t;
        }
        Ok(8.0 * (p.degree() as f64 + 1.0) * f64::EPSILON * total)
    }
}

/// `max |z_i|` over the box for each variable of `p` that occurs (0 for unused ones).
fn magnitudes(p: &Polynomial, domain: &NamedBox) -> Result<Vec<f64>> {
    let used = p.used_vars();
    p.vars()
        .iter()
        .map(|v| {
            if !used.contains(&v.as_str()) {
                return Ok(0.0);
            }
            domain.get(v).map(|i| i.mag()).ok_or_else(|| missing_bound(v))
        })
        .collect()
}

fn missing_bound(v: &str) -> CoreError {
    CoreError::Domain(format!(
        "variable `{v}` needs a bound (it occurs in a term a Taylor model must enclose) but the domain has none"
    ))
}

/// Pieces the heading interval is cut into by [`heading_range`].
pub const HEADING_PIECES: usize = 256;

/// A rigorous enclosure of `{ p(z, sin φ, cos φ) : z ∈ domain, φ ∈ heading }` for a
/// polynomial in the variables of `domain` and two symbols `s_name = sin φ`, `c_name = cos φ`.
///
/// The heading interval is cut into [`HEADING_PIECES`] pieces; on each, `s` and `c` are
/// enclosed by the interval sine and cosine of the piece (which keeps their correlation
/// through `φ` far better than `s, c ∈ [−1, 1]`) and [`poly_range`] bounds `p`; the result is
/// the hull over the pieces.
pub fn heading_range(
    p: &Polynomial,
    domain: &NamedBox,
    s_name: &str,
    c_name: &str,
    heading: Interval,
) -> Result<Interval> {
    let mut hull: Option<Interval> = None;
    for j in 0..HEADING_PIECES {
        let lo = heading.lo + heading.width() * j as f64 / HEADING_PIECES as f64;
        let hi = if j + 1 == HEADING_PIECES {
            heading.hi
        } else {
            heading.lo + heading.width() * (j + 1) as f64 / HEADING_PIECES as f64
        };
        let piece = Interval::new(lo, hi).widen_ulp();
        let mut bx = domain.clone();
        bx.set(s_name, piece.sin());
        bx.set(c_name, piece.cos());
        let r = poly_range(p, &bx)?;
        hull = Some(hull.map_or(r, |h| h.hull(&r)));
    }
    Ok(hull.expect("HEADING_PIECES > 0"))
}

/// A rigorous enclosure of the range of `p` over the box `domain`.
///
/// Two enclosures are intersected: term-wise interval evaluation of `p` itself, and term-wise
/// interval evaluation of the *centred* form `p(m + h) = Σ_β b_β h^β` (`m` the box centre,
/// `h ∈ [lo − m, hi − m]`, even powers evaluated as `[0, r^k]`), which is exact for affine `p` and
/// tight for small boxes. The centred coefficients carry rounding from the shift; a slack of
/// `8(d+1)ε·Σ|c_α|·|B|^α` covers it. Every variable that occurs in `p` must be in the box
/// ([`CoreError::Domain`] names the first one that is not).
pub fn poly_range(p: &Polynomial, domain: &NamedBox) -> Result<Interval> {
    if p.is_zero() {
        return Ok(Interval::point(0.0));
    }
    let used = p.used_vars();
    let mut boxes = Vec::with_capacity(p.vars().len());
    for v in p.vars() {
        if used.contains(&v.as_str()) {
            boxes.push(domain.get(v).ok_or_else(|| missing_bound(v))?);
        } else {
            boxes.push(Interval::point(0.0));
        }
    }
    let direct = termwise(p, &boxes);
    if p.degree() <= 1 && p.terms().all(|(m, _)| m.degree() == 0 || boxes_are_centred(m, &boxes)) {
        return Ok(direct);
    }
    let shifts: Vec<(&str, Polynomial)> = p
        .vars()
        .iter()
        .zip(&boxes)
        .filter(|(v, b)| used.contains(&v.as_str()) && b.mid() != 0.0)
        .map(|(v, b)| (v.as_str(), Polynomial::var(v) + b.mid()))
        .collect();
    if shifts.is_empty() {
        return Ok(direct);
    }
    let centred = p.compose(&shifts).with_vars(p.vars()).expect("same variables");
    let hboxes: Vec<Interval> = boxes.iter().map(|b| (*b - Interval::point(b.mid())).widen_ulp()).collect();
    let mut total = 0.0;
    for (m, c) in p.terms() {
        let mut t = c.abs();
        for (i, &k) in m.exponents().iter().enumerate() {
            if k > 0 {
                t *= powu(boxes[i].mag(), k);
            }
        }
        total += t;
    }
    let slack = 8.0 * (p.degree() as f64 + 1.0) * f64::EPSILON * total;
    let c = termwise(&centred, &hboxes) + Interval::symmetric(slack);
    Ok(direct.intersect(&c).unwrap_or(direct))
}

fn boxes_are_centred(m: &crate::polynomial::Monomial, boxes: &[Interval]) -> bool {
    m.exponents().iter().zip(boxes).all(|(&k, b)| k == 0 || b.mid() == 0.0)
}

/// `Σ c_α Π X_i^{α_i}` in interval arithmetic.
fn termwise(p: &Polynomial, boxes: &[Interval]) -> Interval {
    let mut acc = Interval::point(0.0);
    for (m, c) in p.terms() {
        let mut t = Interval::point(c);
        for (i, &k) in m.exponents().iter().enumerate() {
            if k > 0 {
                t = t * boxes[i].powi(k);
            }
        }
        acc = acc + t;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx1(lo: f64, hi: f64, degree: u32) -> TaylorContext {
        TaylorContext::new(NamedBox::new().with("x", lo, hi).unwrap(), degree)
    }

    /// Returns (max sampled |error|, remainder) after checking containment at every sample.
    fn check_1d(tm: &TaylorModel, f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
        let mut max_err = 0.0f64;
        for k in 0..=4000 {
            let x = lo + (hi - lo) * k as f64 / 4000.0;
            let err = f(x) - tm.poly.eval_named(&[("x", x)]).unwrap();
            assert!(tm.remainder.contains(err), "error {err:e} at x = {x} outside {:?}", tm.remainder);
            max_err = max_err.max(err.abs());
        }
        max_err
    }

    /// Sound on dense samples, and tight: the remainder's magnitude is at most 3× the largest
    /// sampled error. The factor 3 leaves room for the sampling grid missing the extremum and
    /// for the interval enclosure of `f⁽ⁿ⁺²⁾` over `c + H`; the carried `(n+1)`-th term makes
    /// the leading part of the bound exact, so observed ratios are close to 1.
    #[test]
    fn sin_and_cos_remainders_are_sound_and_tight() {
        let domains = [(-0.5, 0.5), (0.2, 1.0), (-1.5, 2.0), (-0.2, 0.2), (2.5, 3.5), (-3.0, 3.0)];
        for &(lo, hi) in &domains {
            for degree in 1..=6 {
                let ctx = ctx1(lo, hi, degree);
                let x = TaylorModel::var("x");
                for (name, tm, f) in [
                    ("sin", ctx.sin(&x).unwrap(), f64::sin as fn(f64) -> f64),
                    ("cos", ctx.cos(&x).unwrap(), f64::cos as fn(f64) -> f64),
                ] {
                    assert!(tm.poly.degree() <= degree);
                    let max_err = check_1d(&tm, f, lo, hi);
                    if max_err > 1e-13 {
                        let ratio = tm.remainder.mag() / max_err;
                        assert!(ratio <= 3.0, "{name} deg {degree} on [{lo},{hi}]: ratio {ratio}");
                    } else {
                        assert!(tm.remainder.mag() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn multivariate_arguments_products_and_compositions() {
        let dom = NamedBox::new().with("x", -0.4, 0.6).unwrap().with("y", -0.3, 0.2).unwrap();
        for degree in [2, 3, 5] {
            let ctx = TaylorContext::new(dom.clone(), degree);
            let x = TaylorModel::var("x");
            let y = TaylorModel::var("y");
            let arg = x.add(&y.scale(2.0));
            type Case = (&'static str, TaylorModel, Box<dyn Fn(f64, f64) -> f64>);
            let cases: Vec<Case> = vec![
                ("sin(x+2y)", ctx.sin(&arg).unwrap(), Box::new(|x: f64, y: f64| (x + 2.0 * y).sin())),
                (
                    "sin x cos y",
                    ctx.mul(&ctx.sin(&x).unwrap(), &ctx.cos(&y).unwrap()).unwrap(),
                    Box::new(|x: f64, y: f64| x.sin() * y.cos()),
                ),
                (
                    "cos(sin x) + y",
                    ctx.cos(&ctx.sin(&x).unwrap()).unwrap().add(&y),
                    Box::new(|x: f64, y: f64| x.sin().cos() + y),
                ),
                (
                    "(x + sin y)^3",
                    ctx.pow(&x.add(&ctx.sin(&y).unwrap()), 3).unwrap(),
                    Box::new(|x: f64, y: f64| (x + y.sin()).powi(3)),
                ),
            ];
            for (name, tm, f) in cases {
                let mut max_err = 0.0f64;
                for i in 0..=120 {
                    for j in 0..=120 {
                        let xv = -0.4 + 1.0 * i as f64 / 120.0;
                        let yv = -0.3 + 0.5 * j as f64 / 120.0;
                        let err = f(xv, yv) - tm.poly.eval_named(&[("x", xv), ("y", yv)]).unwrap();
                        assert!(tm.remainder.contains(err), "{name} deg {degree}: {err:e} ∉ {:?}", tm.remainder);
                        max_err = max_err.max(err.abs());
                    }
                }
                // Products and nested models lose some correlation between remainder and
                // polynomial part (R(p)·J uses the range of p, not its value), so allow 5×.
                let ratio = tm.remainder.mag() / max_err.max(1e-15);
                assert!(ratio <= 5.0 || tm.remainder.mag() < 1e-12, "{name} deg {degree}: ratio {ratio}");
            }
        }
    }

    #[test]
    fn wide_or_unbounded_arguments_fall_back_to_unit_interval() {
        let ctx = ctx1(-4.0, 4.0, 3);
        let s = ctx.sin(&TaylorModel::var("x")).unwrap();
        assert!(s.poly.is_zero() && s.remainder == Interval::new(-1.0, 1.0));
        let none = TaylorContext::new(NamedBox::new(), 3);
        let e = none.sin(&TaylorModel::var("q")).unwrap_err().to_string();
        assert!(e.contains("`q`"), "{e}");
        // Constants are exact.
        assert_eq!(none.cos(&TaylorModel::constant(0.0)).unwrap(), TaylorModel::constant(1.0));
    }

    #[test]
    fn range_enclosure_is_sound_and_exact_for_affine() {
        let dom = NamedBox::new().with("x", 0.2, 1.0).unwrap().with("y", -1.0, 3.0).unwrap();
        let x = Polynomial::var("x");
        let y = Polynomial::var("y");
        let affine = &x * 2.0 - &y + 1.0;
        let r = poly_range(&affine, &dom).unwrap();
        assert!((r.lo - (0.4 - 3.0 + 1.0)).abs() < 1e-12 && (r.hi - (2.0 + 1.0 + 1.0)).abs() < 1e-12);
        let p = &x - x.pow(3) * (1.0 / 6.0) + &x * &y;
        let r = poly_range(&p, &dom).unwrap();
        for i in 0..=50 {
            for j in 0..=50 {
                let (xv, yv) = (0.2 + 0.8 * i as f64 / 50.0, -1.0 + 4.0 * j as f64 / 50.0);
                assert!(r.contains(p.eval_named(&[("x", xv), ("y", yv)]).unwrap()));
            }
        }
        let truncated = TaylorContext { domain: dom, degree: 3, max_degree: Some(1) };
        let tm = truncated.truncate(&TaylorModel::exact(p.clone()), 1).unwrap();
        assert!(tm.poly.degree() <= 1 && !tm.is_exact());
    }
}
