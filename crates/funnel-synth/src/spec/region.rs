//! The region a spec describes: `R^s_p` at a scale `p` (its hull and its bounds in `t`), the
//! scale at which it saturates, the tracking box, and which boxes are symmetric about 0.

use super::data::SynthesisSpec;
use funnel_core::{Interval, NamedBox, TimePolynomial};

impl SynthesisSpec {
    /// The smallest `p` at which every expanded bound reaches `R^max` (1 if some expanded
    /// variable is unbounded in `R^max` or nothing expands).
    pub fn saturation_p(&self) -> f64 {
        let mut p: f64 = 0.0;
        for i in 0..self.ref_vars.len() {
            let Some(x) = self.region_expand[i] else { continue };
            let Some(m) = self.region_max[i] else { return 1.0f64.max(p) };
            let r = self.nominal[i];
            if x.hi > 0.0 {
                p = p.max((m.hi - r) / x.hi);
            }
            if x.lo < 0.0 {
                p = p.max((m.lo - r) / x.lo);
            }
        }
        if p > 0.0 {
            p
        } else {
            1.0
        }
    }

    /// `R^s_p = (r* ⊕ p·R^expand) ∩ R^max`, over the restricted reference variables in order
    /// (unrestricted reference states are absent).
    pub fn region_at(&self, p: f64) -> NamedBox {
        let mut b = NamedBox::new();
        let span = Interval::new(0.0, self.horizon.unwrap_or(0.0));
        for (i, name) in self.ref_vars.iter().enumerate() {
            let r = self.nominal[i];
            // Time-varying bounds: the hull over [0, T].
            if self.horizon.is_some() {
                let tv_max = self.region_max_t[i].as_ref().filter(|(a, c)| !a.is_constant() || !c.is_constant());
                if let (None, Some((lo, hi))) = (self.region_expand[i], tv_max) {
                    b.set(name, Interval::new(lo.range(span).lo, hi.range(span).hi));
                    continue;
                }
                if let (Some(x), false) = (self.region_expand[i], self.nominal_t[i].is_constant()) {
                    let n = self.nominal_t[i].range(span);
                    b.set(name, Interval::new(n.lo + p * x.lo, n.hi + p * x.hi));
                    continue;
                }
            }
            let iv = match (self.region_expand[i], self.region_max[i]) {
                (Some(x), Some(m)) => Interval { lo: (r + p * x.lo).max(m.lo), hi: (r + p * x.hi).min(m.hi) },
                (Some(x), None) => Interval { lo: r + p * x.lo, hi: r + p * x.hi },
                (None, Some(m)) => m,
                // Unrestricted (a reference state that never enters the error dynamics).
                (None, None) => continue,
            };
            b.set(name, iv);
        }
        b
    }

    /// `R^s_p(t)` as polynomial bounds in `t` over the restricted reference variables (constant
    /// polynomials for a time-invariant spec): `nominal(t) + p·R^expand`, or `R^max(t)`, or
    /// their intersection where both are constant.
    pub fn region_at_t(&self, p: f64) -> Vec<(String, TimePolynomial, TimePolynomial)> {
        let mut out = Vec::new();
        let hull = self.region_at(p);
        for (i, name) in self.ref_vars.iter().enumerate() {
            let Some(iv) = hull.get(name) else { continue };
            let tv_max = self.region_max_t[i].as_ref().filter(|(a, b)| !a.is_constant() || !b.is_constant());
            let (lo, hi) = match (self.region_expand[i], tv_max, self.nominal_t[i].is_constant()) {
                (None, Some((a, b)), _) => (a.clone(), b.clone()),
                (Some(x), None, false) => {
                    let shift = |c: f64| {
                        let mut q = self.nominal_t[i].0.clone();
                        q[0] += p * c;
                        TimePolynomial(q)
                    };
                    (shift(x.lo), shift(x.hi))
                }
                _ => (TimePolynomial::constant(iv.lo), TimePolynomial::constant(iv.hi)),
            };
            out.push((name.clone(), lo, hi));
        }
        out
    }

    /// The tracking box `E` as a [`NamedBox`] over the error names that have a bound.
    pub fn tracking_box(&self) -> NamedBox {
        let mut b = NamedBox::new();
        for (n, t) in self.error_vars.iter().zip(&self.tracking) {
            if let Some(t) = t {
                b.set(n, *t);
            }
        }
        b
    }
}

impl SynthesisSpec {
    /// True if the box of reference variable `name` is symmetric about 0 at every `p`
    /// (nominal 0, `region_expand` and `region_max` symmetric or absent).
    pub fn symmetric_about_zero(&self, name: &str) -> bool {
        let Some(i) = self.ref_vars.iter().position(|v| v == name) else { return false };
        let sym = |b: Option<Interval>| b.is_none_or(|b| b.lo == -b.hi);
        self.nominal[i] == 0.0 && sym(self.region_expand[i]) && sym(self.region_max[i])
    }
}
