//! Ellipsoid against sphere: the point–ellipsoid distance, certified by a separating direction.
//!
//! `E ∩ B(p, r) ≠ ∅ ⇔ dist(p, E) ≤ r`. For `p` outside `E`, with `q = p − c`,
//!
//! `dist(p, E) = max_{|n| = 1} ( n·q − √(nᵀ Σ n) )`,
//!
//! the largest gap between `p` and a supporting plane of `E`, attained at the outward normal of
//! the nearest point. The maximiser comes from the secular equation in the principal frame
//! (semi-axes `aᵢ`, coordinates `uᵢ` of `q` along the axes): the nearest point is
//! `xᵢ = aᵢ² uᵢ / (t + aᵢ²)`, where `t > 0` is the root of
//!
//! `F(t) = Σᵢ (aᵢ uᵢ / (t + aᵢ²))² − 1`,
//!
//! and its outward normal is `n ∝ (uᵢ / (t + aᵢ²))ᵢ` — the plane's [`super::intersects_disc`]
//! with a third term. The decision is then made on `n·q − √(nᵀ Σ n)` evaluated with the original
//! `Σ`: *any* `n` gives a lower bound of the distance, so a separation is only reported when some
//! direction proves it. The root finder affects the sharpness of the answer, never its soundness.

use super::ellipse_polygon::UNIT_LIMIT;
use super::ellipsoid::dot;
use super::{at_most, Ellipsoid, CONTACT_SLACK};

/// The iteration bound of the root finder (safeguarded Newton converges in a handful).
const MAX_ITERATIONS: usize = 64;

/// True if the ellipsoid meets the closed ball with the given centre and radius.
///
/// Exact up to rounding and conservative: a separation is reported only when a direction `n`
/// gives `n·(p − c) − √(nᵀ Σ n) > (r + τ) |n|` with
/// `τ = CONTACT_SLACK · (r + a₀ + |p − c|) + 8ε (|p|∞ + |c|∞)` (`a₀` the major semi-axis; the
/// last term covers the rounding of `p − c` far from the origin), which proves
/// `dist(p, E) > r + τ`; the direction is the normal at the nearest point, so a contact is also
/// reported only when `dist(p, E) ≤ r + τ` up to rounding. No allocation; the root finder is
/// bounded. A negative radius is taken as 0 (the ball is its centre); a non-finite centre or
/// radius reports a contact.
pub fn intersects_sphere(e: &Ellipsoid, center: [f64; 3], radius: f64) -> bool {
    if !(center.iter().all(|x| x.is_finite()) && radius.is_finite()) {
        return true;
    }
    let r = radius.max(0.0);
    if at_most(e.level(center), UNIT_LIMIT) {
        return true; // the ball's centre is in the ellipsoid
    }
    let c = e.center();
    let q = [center[0] - c[0], center[1] - c[1], center[2] - c[2]];
    let q_len = dot(q, q).sqrt();
    let (a, axes) = e.principal_axes();
    let magnitude = center.iter().chain(&c).fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = CONTACT_SLACK * (r + a[0] + q_len) + 8.0 * f64::EPSILON * magnitude;
    // |q| − a₀ ≤ dist(p, E) ≤ |q| − a₂: the balls B(c, a₂) ⊆ E ⊆ B(c, a₀) settle most pairs.
    if q_len - a[0] > r + tol {
        return false;
    }
    if q_len - a[2] <= r {
        return true;
    }
    let u = axes.map(|axis| dot(axis, q));
    let a2 = a.map(|x| x * x);
    let t = secular_root(a2, [0, 1, 2].map(|i| (a[i] * u[i]).abs()));
    let coefficient = [0, 1, 2].map(|i| u[i] / (t + a2[i]));
    let n = [0, 1, 2].map(|k| (0..3).map(|i| coefficient[i] * axes[i][k]).sum::<f64>());
    let gap = dot(n, q) - e.spread(n);
    // NaN (a degenerate direction) fails the comparison: a contact.
    at_most(gap, (r + tol) * dot(n, n).sqrt())
}

/// The root `t ≥ 0` of `Σᵢ (auᵢ / (t + aᵢ²))² = 1` for a point outside the ellipsoid
/// (`auᵢ = aᵢ |uᵢ|`), by Newton's method on `Ψ(t) = 1 − S(t)^{-1/2}`,
/// `S(t) = Σᵢ (auᵢ / (t + aᵢ²))²`, safeguarded by bisection.
///
/// `Ψ` is exactly linear when only one term is non-zero (a point on a principal axis) and nearly
/// linear otherwise, where Newton on `F` itself crawls. The bracket starts as
/// `[max(0, maxᵢ (auᵢ − aᵢ²)), √(Σ auᵢ²) − a₂²]`: at the left end the largest term alone is ≥ 1,
/// at the right end every denominator is at least `√(Σ auᵢ²)`.
fn secular_root(a2: [f64; 3], au: [f64; 3]) -> f64 {
    let mut lo = (0..3).fold(0.0f64, |m, i| m.max(au[i] - a2[i]));
    let smallest = a2[0].min(a2[1]).min(a2[2]);
    let mut hi = ((au[0] * au[0] + au[1] * au[1] + au[2] * au[2]).sqrt() - smallest).max(lo);
    let mut t = lo;
    for _ in 0..MAX_ITERATIONS {
        let d = a2.map(|x| t + x);
        let ratio = [au[0] / d[0], au[1] / d[1], au[2] / d[2]];
        let s = dot(ratio, ratio);
        if s > 1.0 {
            lo = t;
        } else if s < 1.0 {
            hi = t;
        } else {
            return t;
        }
        // Ψ' = −S' / (2 S^{3/2}) with −S'/2 = Σ ratioᵢ² / dᵢ, so the Newton step −Ψ/Ψ' is
        // S (√S − 1) / Σ ratioᵢ² / dᵢ.
        let slope = (0..3).map(|i| ratio[i] * ratio[i] / d[i]).sum::<f64>();
        let mut next = t + s * (s.sqrt() - 1.0) / slope;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - t).abs() <= 4.0 * f64::EPSILON * next.abs() || at_most(hi, lo) {
            return next;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::{ellipsoid, sphere_point};

    #[test]
    fn centre_inside_far_away_and_swallowing() {
        let e = ellipsoid([1.0, 2.0, 3.0], [3.0, 0.5, 0.2], (0.7, 0.3, -0.4));
        assert!(intersects_sphere(&e, [1.2, 2.1, 3.0], 1e-6), "centre inside");
        assert!(!intersects_sphere(&e, [30.0, -20.0, 5.0], 1.0), "far away");
        assert!(intersects_sphere(&e, [1.0, 2.0, 3.0], 100.0), "sphere swallows the ellipsoid");
        assert!(intersects_sphere(&e, [10.0, 2.0, 3.0], 100.0));
    }

    #[test]
    fn tangent_spheres_touch_and_slightly_farther_ones_do_not() {
        for (a, angles) in [
            ([1.0, 1.0, 1.0], (0.0, 0.0, 0.0)),
            ([3.0, 0.5, 0.2], (0.7, 0.3, -0.4)),
            ([2.0, 2e-2, 2e-2], (-1.2, 0.8, 0.1)),
            ([1.0, 1.0, 1e-2], (2.9, -0.5, 1.7)),
        ] {
            let center = [0.5, -1.5, 2.0];
            let e = ellipsoid(center, a, angles);
            for k in 0..200 {
                let (y, n) = e_boundary(&e, sphere_point(k, 200));
                for r in [1e-3, 0.1, 2.0] {
                    let p = [0, 1, 2].map(|i| y[i] + r * n[i]);
                    assert!(intersects_sphere(&e, p, r), "tangent: {a:?} k {k} r {r}");
                    // Beyond the slack τ ≤ 1e-9 (r + a₀ + |q|) < 1e-8.
                    let far = 1e-7 * (1.0 + a[0]);
                    let p = [0, 1, 2].map(|i| y[i] + (r + far) * n[i]);
                    assert!(!intersects_sphere(&e, p, r), "clear: {a:?} k {k} r {r}");
                }
            }
        }
    }

    /// The boundary point `c + L u` for the unit vector `u`, and the outward unit normal there
    /// (`∝ Σ⁻¹ (y − c) = L⁻ᵀ u`).
    fn e_boundary(e: &Ellipsoid, u: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let l = e.cholesky();
        let c = e.center();
        let y = [0, 1, 2].map(|i| c[i] + (0..3).map(|j| l[i][j] * u[j]).sum::<f64>());
        let n = e.unwhiten_direction(u);
        let len = dot(n, n).sqrt();
        (y, n.map(|x| x / len))
    }

    #[test]
    fn spheres_centred_on_the_principal_axes() {
        // Two terms of the secular equation vanish: the nearest points are the vertices.
        let e = Ellipsoid::new([0.0; 3], [[4.0, 0.0, 0.0], [0.0, 0.25, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        assert!(intersects_sphere(&e, [0.0, 0.8, 0.0], 0.3 + 1e-12));
        assert!(!intersects_sphere(&e, [0.0, 0.8, 0.0], 0.3 - 1e-7));
        assert!(intersects_sphere(&e, [2.5, 0.0, 0.0], 0.5));
        assert!(!intersects_sphere(&e, [2.5, 0.0, 0.0], 0.5 - 1e-7));
        assert!(intersects_sphere(&e, [0.0, 0.0, -1.5], 0.5));
        assert!(!intersects_sphere(&e, [0.0, 0.0, -1.5], 0.5 - 1e-7));
    }

    #[test]
    fn non_finite_and_negative_radius() {
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert!(intersects_sphere(&e, [f64::NAN, 0.0, 0.0], 1.0));
        assert!(intersects_sphere(&e, [9.0, 0.0, 0.0], f64::INFINITY));
        assert!(!intersects_sphere(&e, [3.0, 0.0, 0.0], -1.0));
        assert!(intersects_sphere(&e, [0.5, 0.0, 0.0], -1.0));
        // Finite but huge: no panic.
        let _ = intersects_sphere(&e, [1e308, -1e308, 1e308], 1e308);
    }

    #[test]
    fn the_root_solves_the_secular_equation() {
        for (a, u) in [
            ([3.0, 0.5, 0.2], [4.0, 1.0, 0.3]),
            ([1.0, 1e-2, 1e-2], [0.2, 0.5, -0.1]),
            ([2.0, 1.0, 0.5], [0.0, 3.0, 0.0]),
            ([2.0, 1.0, 0.5], [5.0, 0.0, 0.0]),
            ([2.0, 1.0, 0.5], [0.0, 0.0, 0.9]),
        ] {
            let a2 = a.map(|x| x * x);
            let t = secular_root(a2, [0, 1, 2].map(|i| (a[i] * u[i]).abs()));
            let f: f64 = (0..3).map(|i| (a[i] * u[i] / (t + a2[i])).powi(2)).sum::<f64>() - 1.0;
            assert!(f.abs() < 1e-12, "a {a:?} u {u:?}: F = {f}");
        }
    }
}
