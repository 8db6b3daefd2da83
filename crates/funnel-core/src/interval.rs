//! Closed intervals `[lo, hi]` with outward-safe arithmetic, and named boxes of them.
//!
//! Interval arithmetic gives rigorous enclosures: for `x ∈ X`, `y ∈ Y`, `x ∘ y ∈ X ∘ Y`. Each
//! operation widens its result by one ulp on each side ([`Interval::widen_ulp`]) so that
//! floating-point rounding can never make an enclosure too small.

use crate::error::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Neg, Sub};

/// A closed interval `[lo, hi]` with `lo ≤ hi`, both finite.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "[f64; 2]", try_from = "[f64; 2]")]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`, checked: both finite and `lo ≤ hi`. `name` labels the error.
    pub fn checked(name: &str, lo: f64, hi: f64) -> Result<Self> {
        if !lo.is_finite() {
            return Err(CoreError::NotFinite { what: format!("lower bound of `{name}`"), value: lo });
        }
        if !hi.is_finite() {
            return Err(CoreError::NotFinite { what: format!("upper bound of `{name}`"), value: hi });
        }
        if lo > hi {
            return Err(CoreError::EmptyInterval { name: name.to_string(), lo, hi });
        }
        Ok(Self { lo, hi })
    }

    /// `[lo, hi]` for trusted input (`lo ≤ hi`); prefer [`Interval::checked`] for user data.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The degenerate interval `[x, x]`.
    pub const fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// `[−r, r]`.
    pub fn symmetric(r: f64) -> Self {
        Self { lo: -r.abs(), hi: r.abs() }
    }

    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// `(lo + hi)/2`.
    pub fn mid(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// `max(|lo|, |hi|)`.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// `x ∈ [lo, hi]`.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// `other ⊆ self`.
    pub fn contains_interval(&self, other: &Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// The smallest interval containing both.
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval { lo: self.lo.min(other.lo), hi: self.hi.max(other.hi) }
    }

    /// The intersection, or `None` if disjoint.
    pub fn intersect(&self, other: &Interval) -> Option<Interval> {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// Widens by one unit in the last place on each side (outward rounding).
    pub fn widen_ulp(self) -> Interval {
        Interval { lo: next_down(self.lo), hi: next_up(self.hi) }
    }

    /// `x ↦ c·x` applied to the interval.
    pub fn scale(self, c: f64) -> Interval {
        if c >= 0.0 {
            Interval { lo: self.lo * c, hi: self.hi * c }.widen_ulp()
        } else {
            Interval { lo: self.hi * c, hi: self.lo * c }.widen_ulp()
        }
    }

    /// `Xⁿ`, tight for even powers of intervals containing 0.
    pub fn powi(self, n: u32) -> Interval {
        if n == 0 {
            return Interval::point(1.0);
        }
        let a = crate::polynomial::powu(self.lo, n);
        let b = crate::polynomial::powu(self.hi, n);
        let r = if n % 2 == 1 || self.lo >= 0.0 {
            Interval { lo: a, hi: b }
        } else if self.hi <= 0.0 {
            Interval { lo: b, hi: a }
        } else {
            Interval { lo: 0.0, hi: a.max(b) }
        };
        // powi may be off by a few ulps; widen proportionally.
        let slack = 4.0 * f64::EPSILON * r.mag();
        Interval { lo: r.lo - slack, hi: r.hi + slack }
    }
}

impl Interval {
    /// A rigorous enclosure of `{cos x : x ∈ X}`.
    ///
    /// The end values are widened by a few ulps (libm's `cos` is accurate to within one ulp)
    /// and raised to `±1` when `X` contains an extremum `kπ` (tested with a small outward
    /// tolerance, so an extremum near an end is always included). Intervals of width `≥ 2π`
    /// give `[−1, 1]`.
    pub fn cos(self) -> Interval {
        use std::f64::consts::PI;
        if !self.lo.is_finite() || !self.hi.is_finite() || self.width() >= 2.0 * PI {
            return Interval::new(-1.0, 1.0);
        }
        let a = self.lo.cos();
        let b = self.hi.cos();
        let mut lo = a.min(b);
        let mut hi = a.max(b);
        let tol = 1e-12 * (1.0 + self.mag());
        let n0 = ((self.lo - tol) / PI).ceil() as i64;
        let n1 = ((self.hi + tol) / PI).floor() as i64;
        for n in n0..=n1 {
            if n.rem_euclid(2) == 0 {
                hi = 1.0;
            } else {
                lo = -1.0;
            }
        }
        let slack = 4.0 * f64::EPSILON;
        Interval { lo: (lo - slack).max(-1.0), hi: (hi + slack).min(1.0) }
    }

    /// A rigorous enclosure of `{sin x : x ∈ X}`, as `cos(X − π/2)` with `π/2` enclosed.
    pub fn sin(self) -> Interval {
        let half_pi = Interval { lo: std::f64::consts::FRAC_PI_2, hi: std::f64::consts::FRAC_PI_2 }.widen_ulp();
        (self - half_pi).cos()
    }

    /// True if the interval is the single point `0`.
    pub fn is_zero(&self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }
}

impl From<Interval> for [f64; 2] {
    fn from(i: Interval) -> Self {
        [i.lo, i.hi]
    }
}

impl TryFrom<[f64; 2]> for Interval {
    type Error = CoreError;
    fn try_from(v: [f64; 2]) -> Result<Self> {
        Interval::checked("interval", v[0], v[1])
    }
}

fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval { lo: self.lo + o.lo, hi: self.hi + o.hi }.widen_ulp()
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval { lo: self.lo - o.hi, hi: self.hi - o.lo }.widen_ulp()
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval { lo: -self.hi, hi: -self.lo }
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval { lo, hi }.widen_ulp()
    }
}

/// A box: an ordered list of named intervals, e.g. the region of reference variables or the
/// tracking box of the errors. Names are unique.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NamedBox {
    entries: Vec<(String, Interval)>,
}

impl NamedBox {
    /// The empty box (no variables).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds or replaces the interval of `name`.
    pub fn set(&mut self, name: &str, interval: Interval) {
        match self.entries.iter_mut().find(|(n, _)| n == name) {
            Some(e) => e.1 = interval,
            None => self.entries.push((name.to_string(), interval)),
        }
    }

    /// The box of `(name, lo, hi)` triples, each interval checked; a later name replaces an
    /// earlier one, as with [`NamedBox::set`].
    pub fn of(bounds: &[(&str, f64, f64)]) -> Result<Self> {
        bounds.iter().try_fold(Self::new(), |b, &(name, lo, hi)| b.with(name, lo, hi))
    }

    /// Builder form of [`NamedBox::set`], with the interval checked.
    pub fn with(mut self, name: &str, lo: f64, hi: f64) -> Result<Self> {
        self.set(name, Interval::checked(name, lo, hi)?);
        Ok(self)
    }

    /// The interval of `name`.
    pub fn get(&self, name: &str) -> Option<Interval> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, i)| *i)
    }

    /// The variable names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> + '_ {
        self.entries.iter().map(|(n, _)| n.as_str())
    }

    /// `(name, interval)` pairs, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, Interval)> + '_ {
        self.entries.iter().map(|(n, i)| (n.as_str(), *i))
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if the box has no variables.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// True if every named value lies in its interval; names the box does not have are ignored.
    pub fn contains(&self, point: &[(&str, f64)]) -> bool {
        point.iter().all(|(n, x)| self.get(n).is_none_or(|i| i.contains(*x)))
    }

    /// Adds every entry of `other` (replacing ours where names coincide).
    pub fn merge(&mut self, other: &NamedBox) {
        for (n, i) in other.iter() {
            self.set(n, i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_of_triples_is_the_box_built_one_by_one() {
        let b = NamedBox::of(&[("x", -1.0, 1.0), ("y", 0.0, 2.0), ("x", -0.5, 0.5)]).unwrap();
        assert_eq!(b, NamedBox::new().with("x", -0.5, 0.5).unwrap().with("y", 0.0, 2.0).unwrap());
        assert!(NamedBox::of(&[("x", 1.0, -1.0)]).unwrap_err().to_string().contains('x'));
    }

    #[test]
    fn arithmetic_encloses_every_combination() {
        let a = Interval::new(-1.0, 2.0);
        let b = Interval::new(0.5, 3.0);
        for &x in &[-1.0, -0.3, 0.0, 1.7, 2.0] {
            for &y in &[0.5, 1.0, 2.2, 3.0] {
                assert!((a + b).contains(x + y));
                assert!((a - b).contains(x - y));
                assert!((a * b).contains(x * y));
                assert!(a.powi(2).contains(x * x));
                assert!(a.powi(3).contains(x * x * x));
            }
        }
        // Tight, not just sound.
        assert!((a.powi(2).lo - 0.0).abs() < 1e-12 && (a.powi(2).hi - 4.0).abs() < 1e-12);
        assert!(((a * b).lo + 3.0).abs() < 1e-12 && ((a * b).hi - 6.0).abs() < 1e-12);
    }

    #[test]
    fn checked_rejects_nan_and_empty() {
        assert!(matches!(Interval::checked("u", f64::NAN, 1.0), Err(CoreError::NotFinite { .. })));
        assert!(matches!(Interval::checked("u", 2.0, 1.0), Err(CoreError::EmptyInterval { .. })));
        let e = Interval::checked("u", 2.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("`u`"), "{e}");
        assert!(serde_json::from_str::<Interval>("[3, 1]").is_err());
    }

    #[test]
    fn sin_cos_enclosures_are_sound_and_tight() {
        let cases = [(-0.5, 0.5), (0.2, 1.0), (1.0, 2.0), (-3.5, -2.9), (2.0, 7.0), (-10.0, -9.0)];
        for &(lo, hi) in &cases {
            let x = Interval::new(lo, hi);
            let (s, c) = (x.sin(), x.cos());
            let (mut smin, mut smax, mut cmin, mut cmax) = (1.0f64, -1.0f64, 1.0f64, -1.0f64);
            for k in 0..=2000 {
                let t = lo + (hi - lo) * k as f64 / 2000.0;
                assert!(s.contains(t.sin()) && c.contains(t.cos()), "{t} in [{lo}, {hi}]");
                smin = smin.min(t.sin());
                smax = smax.max(t.sin());
                cmin = cmin.min(t.cos());
                cmax = cmax.max(t.cos());
            }
            // Tight: within the sampling resolution of the true range.
            assert!(s.lo > smin - 1e-5 && s.hi < smax + 1e-5, "sin [{lo},{hi}] -> {s:?}");
            assert!(c.lo > cmin - 1e-5 && c.hi < cmax + 1e-5, "cos [{lo},{hi}] -> {c:?}");
        }
        assert_eq!(Interval::new(0.0, 7.0).cos(), Interval::new(-1.0, 1.0));
    }
}
