//! Admissible reference regions: time-varying boxes `R^s(t)`.
//!
//! A region bounds every reference variable `r_i` (reference states and inputs) between two
//! polynomials in time: `lo_i(t) ≤ r_i ≤ hi_i(t)` for `t ∈ [0, T]` (the generator's
//! admissible region `R^s(t)`, docs/GUIDE.md §3). A time-invariant region has constant bounds
//! and no horizon. Bounds are stored as coefficient lists in `t` (`[c0, c1, …]` means
//! `c0 + c1·t + …`), as in the generator file format.

use crate::error::{CoreError, Result};
use crate::interval::{Interval, NamedBox};
use serde::{Deserialize, Serialize};

/// A polynomial in the single variable `t`, as its coefficient list `[c0, c1, …]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TimePolynomial(pub Vec<f64>);

impl TimePolynomial {
    /// The constant `c`.
    pub fn constant(c: f64) -> Self {
        Self(vec![c])
    }

    /// `Σ c_k t^k` by Horner's rule.
    pub fn eval(&self, t: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }

    /// An enclosure of `{ p(t) : t ∈ T }` by interval Horner evaluation (rigorous).
    pub fn range(&self, t: Interval) -> Interval {
        self.0.iter().rev().fold(Interval::point(0.0), |acc, c| acc * t + Interval::point(*c))
    }

    /// True if the polynomial does not depend on `t`.
    pub fn is_constant(&self) -> bool {
        self.0.iter().skip(1).all(|c| *c == 0.0)
    }

    /// Degree in `t` (`0` for constants).
    pub fn degree(&self) -> usize {
        self.0.iter().rposition(|c| *c != 0.0).unwrap_or(0)
    }
}

/// The bounds of one reference variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionBound {
    /// The reference variable (`theta_r`, `u_r`, …).
    pub name: String,
    /// `lo(t)`.
    pub lower: TimePolynomial,
    /// `hi(t)`.
    pub upper: TimePolynomial,
}

/// A time-varying box `R^s(t) = { r : lo_i(t) ≤ r_i ≤ hi_i(t) }` over the reference variables,
/// valid on `[0, T]` (`horizon = Some(T)`) or for all time (`None`, constant bounds only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RegionData")]
pub struct Region {
    bounds: Vec<RegionBound>,
    horizon: Option<f64>,
}

/// The unvalidated form a region is read from; [`Region`] is only built through validation.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RegionData {
    bounds: Vec<RegionBound>,
    horizon: Option<f64>,
}

impl TryFrom<RegionData> for Region {
    type Error = CoreError;
    fn try_from(d: RegionData) -> Result<Self> {
        Region::new(d.bounds, d.horizon)
    }
}

/// Subdivision depth of the rigorous non-emptiness check (2^depth pieces at most).
const EMPTINESS_DEPTH: u32 = 12;

impl Region {
    /// A time-invariant box.
    pub fn constant(b: &NamedBox) -> Self {
        Self {
            bounds: b
                .iter()
                .map(|(n, i)| RegionBound {
                    name: n.to_string(),
                    lower: TimePolynomial::constant(i.lo),
                    upper: TimePolynomial::constant(i.hi),
                })
                .collect(),
            horizon: None,
        }
    }

    /// A region from its bounds, validated (see [`Region::validate`]).
    pub fn new(bounds: Vec<RegionBound>, horizon: Option<f64>) -> Result<Self> {
        let r = Self { bounds, horizon };
        r.validate()?;
        Ok(r)
    }

    /// Checks the region: unique names, finite coefficients, a positive finite horizon when
    /// given, constant bounds when there is no horizon, and `lo_i(t) ≤ hi_i(t)` on the whole of
    /// `[0, T]` (proved by interval evaluation on a subdivision, not by sampling).
    pub fn validate(&self) -> Result<()> {
        if let Some(t) = self.horizon {
            if !(t.is_finite() && t > 0.0) {
                return Err(CoreError::Spec(format!("region horizon must be a positive number of seconds, got {t}")));
            }
        }
        for (k, b) in self.bounds.iter().enumerate() {
            if self.bounds[..k].iter().any(|o| o.name == b.name) {
                return Err(CoreError::DuplicateVariable(b.name.clone()));
            }
            for (side, p) in [("lower", &b.lower), ("upper", &b.upper)] {
                if p.0.is_empty() {
                    return Err(CoreError::Spec(format!("{side} bound of `{}` has no coefficients", b.name)));
                }
                for &c in &p.0 {
                    if !c.is_finite() {
                        return Err(CoreError::NotFinite { what: format!("{side} bound of `{}`", b.name), value: c });
                    }
                }
                if self.horizon.is_none() && !p.is_constant() {
                    return Err(CoreError::Spec(format!(
                        "{side} bound of `{}` depends on t but the region has no horizon",
                        b.name
                    )));
                }
            }
            let gap = TimePolynomial(sub_coeffs(&b.upper.0, &b.lower.0));
            let span = Interval::new(0.0, self.horizon.unwrap_or(0.0));
            if let Some(t) = first_negative(&gap, span, EMPTINESS_DEPTH) {
                return Err(CoreError::EmptyInterval {
                    name: format!("{} at t = {t}", b.name),
                    lo: b.lower.eval(t),
                    hi: b.upper.eval(t),
                });
            }
        }
        Ok(())
    }

    /// The horizon `T`, or `None` for a time-invariant region.
    pub fn horizon(&self) -> Option<f64> {
        self.horizon
    }

    /// True if some bound depends on time.
    pub fn is_time_varying(&self) -> bool {
        self.bounds.iter().any(|b| !b.lower.is_constant() || !b.upper.is_constant())
    }

    /// The per-variable bounds, in order.
    pub fn bounds(&self) -> &[RegionBound] {
        &self.bounds
    }

    /// The variable names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> + '_ {
        self.bounds.iter().map(|b| b.name.as_str())
    }

    /// The box `R^s(t)` at one time.
    pub fn at(&self, t: f64) -> NamedBox {
        let mut b = NamedBox::new();
        for rb in &self.bounds {
            b.set(&rb.name, Interval::new(rb.lower.eval(t), rb.upper.eval(t)));
        }
        b
    }

    /// The bounds of variable `k` at time `t`, `(lo, hi)`.
    pub fn bounds_at(&self, k: usize, t: f64) -> (f64, f64) {
        let b = &self.bounds[k];
        (b.lower.eval(t), b.upper.eval(t))
    }

    /// The smallest box containing `R^s(t)` for every `t ∈ [0, T]` (rigorous).
    pub fn hull(&self) -> NamedBox {
        let span = Interval::new(0.0, self.horizon.unwrap_or(0.0));
        let mut b = NamedBox::new();
        for rb in &self.bounds {
            b.set(&rb.name, Interval::new(rb.lower.range(span).lo, rb.upper.range(span).hi));
        }
        b
    }

    /// True if `t` is in the region's time span and the reference values `r` (aligned with
    /// [`Region::bounds`]) lie in `R^s(t)`, with tolerance `tol` on every bound.
    pub fn contains(&self, t: f64, r: &[f64], tol: f64) -> bool {
        if r.len() != self.bounds.len() || t < 0.0 || self.horizon.is_some_and(|h| t > h) {
            return false;
        }
        self.bounds.iter().zip(r).all(|(b, &x)| b.lower.eval(t) - tol <= x && x <= b.upper.eval(t) + tol)
    }
}

fn sub_coeffs(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len())).map(|k| a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0)).collect()
}

/// A time in `span` where `p < 0`, if there is one. Interval evaluation proves `p ≥ 0` on
/// pieces; pieces it cannot decide are split, and at the depth limit the midpoint is tested.
fn first_negative(p: &TimePolynomial, span: Interval, depth: u32) -> Option<f64> {
    if p.range(span).lo >= 0.0 {
        return None;
    }
    for t in [span.lo, span.mid(), span.hi] {
        if p.eval(t) < 0.0 {
            return Some(t);
        }
    }
    if depth == 0 || span.width() == 0.0 {
        return None;
    }
    let m = span.mid();
    first_negative(p, Interval::new(span.lo, m), depth - 1)
        .or_else(|| first_negative(p, Interval::new(m, span.hi), depth - 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stopping() -> Region {
        // v_r ∈ [1.0, 2.0]·(1 − t) on [0, 1], as in the vehicle's stopping task.
        Region::new(
            vec![RegionBound {
                name: "v_r".into(),
                lower: TimePolynomial(vec![1.0, -1.0]),
                upper: TimePolynomial(vec![2.0, -2.0]),
            }],
            Some(1.0),
        )
        .unwrap()
    }

    #[test]
    fn time_varying_bounds_evaluate_and_contain() {
        let r = stopping();
        assert!(r.is_time_varying());
        assert_eq!(r.bounds_at(0, 0.5), (0.5, 1.0));
        assert!(r.contains(0.5, &[0.75], 0.0));
        assert!(!r.contains(0.5, &[1.1], 0.0));
        assert!(!r.contains(1.5, &[0.0], 0.0), "outside the horizon");
        let h = r.hull().get("v_r").unwrap();
        assert!(h.lo <= 0.0 && h.hi >= 2.0 && h.hi < 2.0 + 1e-12);
    }

    #[test]
    fn bounds_that_cross_inside_the_horizon_are_rejected() {
        // lo = 0.5 + t crosses hi = 1 at t = 0.5: empty on (0.5, 1].
        let bad = Region::new(
            vec![RegionBound {
                name: "v_r".into(),
                lower: TimePolynomial(vec![0.5, 1.0]),
                upper: TimePolynomial::constant(1.0),
            }],
            Some(1.0),
        );
        let e = bad.unwrap_err().to_string();
        assert!(e.contains("v_r"), "{e}");
        let nan = Region::new(
            vec![RegionBound {
                name: "u_r".into(),
                lower: TimePolynomial::constant(f64::NAN),
                upper: TimePolynomial::constant(1.0),
            }],
            None,
        );
        assert!(matches!(nan, Err(CoreError::NotFinite { .. })));
        let drift = Region::new(
            vec![RegionBound {
                name: "u_r".into(),
                lower: TimePolynomial(vec![0.0, 1.0]),
                upper: TimePolynomial::constant(1.0),
            }],
            None,
        );
        assert!(drift.unwrap_err().to_string().contains("no horizon"));
    }

    #[test]
    fn json_round_trip() {
        let r = stopping();
        let s = serde_json::to_string(&r).unwrap();
        assert!(s.contains("\"lower\":[1.0,-1.0]"), "{s}");
        let back: Region = serde_json::from_str(&s).unwrap();
        assert_eq!(back, r);
        let crossed = s.replace("[2.0,-2.0]", "[0.5,0.0]");
        assert!(serde_json::from_str::<Region>(&crossed).is_err(), "validated on load");
    }
}
