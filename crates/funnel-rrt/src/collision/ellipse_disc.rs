//! Ellipse against disc: the point–ellipse distance, certified by a separating direction.
//!
//! `E ∩ B(p, r) ≠ ∅ ⇔ dist(p, E) ≤ r`. For `p` outside `E`, with `q = p − c`,
//!
//! `dist(p, E) = max_{|n| = 1} ( n·q − √(nᵀ Σ n) )`,
//!
//! the largest gap between `p` and a supporting line of `E`, attained at the outward normal of
//! the nearest point. The maximiser comes from Eberly's secular equation in the principal frame
//! (semi-axes `a ≥ b`, coordinates `(u, v)` of `q`): the nearest point is
//! `x = (a² u / (t + a²), b² v / (t + b²))`, where `t > 0` is the root of
//!
//! `F(t) = (a u / (t + a²))² + (b v / (t + b²))² − 1`,
//!
//! and its outward normal is `n ∝ (u / (t + a²), v / (t + b²))`. The decision is then made on
//! `n·q − √(nᵀ Σ n)` evaluated with the original `Σ`: *any* `n` gives a lower bound of the
//! distance, so a separation is only reported when some direction proves it. The root finder
//! affects the sharpness of the answer, never its soundness.

use super::ellipse_polygon::UNIT_LIMIT;
use super::{at_most, Ellipse, CONTACT_SLACK};

/// The iteration bound of the root finder (safeguarded Newton converges in a handful).
const MAX_ITERATIONS: usize = 48;

/// True if the ellipse meets the closed disc with the given centre and radius.
///
/// Exact up to rounding and conservative: a separation is reported only when a direction `n`
/// gives `n·(p − c) − √(nᵀ Σ n) > (r + τ) |n|` with `τ = CONTACT_SLACK · (r + a + |p − c|)`
/// (`a` the major semi-axis), which proves `dist(p, E) > r + τ`; the direction is the normal at
/// the nearest point, so a contact is also reported only when `dist(p, E) ≤ r + τ` up to
/// rounding. No allocation; the root finder is bounded. A negative radius is taken as 0 (the
/// disc is its centre); a non-finite centre or radius reports a contact.
pub fn intersects_disc(e: &Ellipse, center: [f64; 2], radius: f64) -> bool {
    if !(center[0].is_finite() && center[1].is_finite() && radius.is_finite()) {
        return true;
    }
    let r = radius.max(0.0);
    if at_most(e.level(center), UNIT_LIMIT) {
        return true; // the disc's centre is in the ellipse
    }
    let c = e.center();
    let q = [center[0] - c[0], center[1] - c[1]];
    let q_len = q[0].hypot(q[1]);
    let (a, b, axis) = e.principal_axes();
    let tol = CONTACT_SLACK * (r + a + q_len);
    // |q| − a ≤ dist(p, E) ≤ |q| − b: the discs B(c, b) ⊂ E ⊂ B(c, a) settle most pairs.
    if q_len - a > r + tol {
        return false;
    }
    if q_len - b <= r {
        return true;
    }
    let minor = [-axis[1], axis[0]];
    let (u, v) = (q[0] * axis[0] + q[1] * axis[1], q[0] * minor[0] + q[1] * minor[1]);
    let (a2, b2) = (a * a, b * b);
    let t = secular_root(a2, b2, (a * u).abs(), (b * v).abs());
    let (nu, nv) = (u / (t + a2), v / (t + b2));
    let n = [nu * axis[0] + nv * minor[0], nu * axis[1] + nv * minor[1]];
    let [[s00, s01], [_, s11]] = e.shape();
    let support = (s00 * n[0] * n[0] + 2.0 * s01 * n[0] * n[1] + s11 * n[1] * n[1]).max(0.0).sqrt();
    let gap = n[0] * q[0] + n[1] * q[1] - support;
    // NaN (a degenerate direction) fails the comparison: a contact.
    at_most(gap, (r + tol) * n[0].hypot(n[1]))
}

/// The root `t ≥ 0` of `(au / (t + a²))² + (bv / (t + b²))² = 1` for a point outside the
/// ellipse (`au = a|u|`, `bv = b|v|`), by Newton's method on `Ψ(t) = 1 − S(t)^{-1/2}`,
/// `S(t) = (au / (t + a²))² + (bv / (t + b²))²`, safeguarded by bisection.
///
/// `Ψ` is exactly linear when one term vanishes (a point on a principal axis) and nearly
/// linear otherwise, where Newton on `F` itself crawls (`F` behaves like `1/t²` near `−b²`).
/// The bracket starts as `[max(0, au − a², bv − b²), √(au² + bv²) − b²]` (`F ≥ 0` at the left
/// end, `F ≤ 0` at the right).
fn secular_root(a2: f64, b2: f64, au: f64, bv: f64) -> f64 {
    let mut lo = 0.0f64.max(au - a2).max(bv - b2);
    let mut hi = ((au * au + bv * bv).sqrt() - b2).max(lo);
    let mut t = lo;
    for _ in 0..MAX_ITERATIONS {
        let (da, db) = (t + a2, t + b2);
        let (ra, rb) = (au / da, bv / db);
        let s = ra * ra + rb * rb;
        if s > 1.0 {
            lo = t;
        } else if s < 1.0 {
            hi = t;
        } else {
            return t;
        }
        // Ψ' = −S' / (2 S^{3/2}) with −S'/2 = ra²/da + rb²/db, so the Newton step −Ψ/Ψ' is
        // S (√S − 1) / (ra²/da + rb²/db).
        let slope = ra * ra / da + rb * rb / db;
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

    fn rotated(center: [f64; 2], a: f64, b: f64, angle: f64) -> Ellipse {
        Ellipse::from_axes(center, a, b, angle).unwrap()
    }

    /// The boundary point at parameter `theta` and its outward unit normal.
    fn boundary(center: [f64; 2], a: f64, b: f64, angle: f64, theta: f64) -> ([f64; 2], [f64; 2]) {
        let (s, c) = angle.sin_cos();
        let (x, y) = (a * theta.cos(), b * theta.sin());
        let (nx, ny) = (theta.cos() / a, theta.sin() / b);
        let len = nx.hypot(ny);
        let p = [center[0] + c * x - s * y, center[1] + s * x + c * y];
        (p, [(c * nx - s * ny) / len, (s * nx + c * ny) / len])
    }

    #[test]
    fn centre_inside_far_away_and_swallowing() {
        let e = rotated([1.0, 2.0], 3.0, 0.5, 0.7);
        assert!(intersects_disc(&e, [1.2, 2.1], 1e-6), "centre inside");
        assert!(!intersects_disc(&e, [30.0, -20.0], 1.0), "far away");
        assert!(intersects_disc(&e, [1.0, 2.0], 100.0), "disc swallows the ellipse");
        assert!(intersects_disc(&e, [10.0, 2.0], 100.0));
    }

    #[test]
    fn tangent_discs_touch_and_slightly_farther_ones_do_not() {
        for (a, b, angle) in [(1.0, 1.0, 0.0), (3.0, 0.5, 0.7), (2.0, 2e-3, -1.2), (1.0, 1e-3, 2.9)] {
            let center = [0.5, -1.5];
            let e = rotated(center, a, b, angle);
            for k in 0..97 {
                let theta = k as f64 * std::f64::consts::TAU / 97.0;
                let (y, n) = boundary(center, a, b, angle, theta);
                for r in [1e-3, 0.1, 2.0] {
                    let p = [y[0] + r * n[0], y[1] + r * n[1]];
                    assert!(intersects_disc(&e, p, r), "tangent: a {a} b {b} θ {theta} r {r}");
                    // Beyond the slack τ ≤ 1e-9 (r + a + |q|) < 1e-8.
                    let far = 1e-7 * (1.0 + a);
                    let p = [y[0] + (r + far) * n[0], y[1] + (r + far) * n[1]];
                    assert!(!intersects_disc(&e, p, r), "clear: a {a} b {b} θ {theta} r {r}");
                }
            }
        }
    }

    #[test]
    fn discs_centred_on_the_principal_axes() {
        // One term of the secular equation vanishes: the nearest points are the co-vertex
        // (0, 0.5) and the vertex (2, 0).
        let e = rotated([0.0, 0.0], 2.0, 0.5, 0.0);
        assert!(intersects_disc(&e, [0.0, 0.8], 0.3 + 1e-12));
        assert!(!intersects_disc(&e, [0.0, 0.8], 0.3 - 1e-7));
        assert!(intersects_disc(&e, [2.5, 0.0], 0.5));
        assert!(!intersects_disc(&e, [2.5, 0.0], 0.5 - 1e-7));
    }

    #[test]
    fn non_finite_and_negative_radius() {
        let e = Ellipse::disc([0.0, 0.0], 1.0).unwrap();
        assert!(intersects_disc(&e, [f64::NAN, 0.0], 1.0));
        assert!(intersects_disc(&e, [9.0, 0.0], f64::INFINITY));
        assert!(!intersects_disc(&e, [3.0, 0.0], -1.0));
        assert!(intersects_disc(&e, [0.5, 0.0], -1.0));
    }

    #[test]
    fn the_root_solves_the_secular_equation() {
        for (a, b, u, v) in [(3.0, 0.5, 4.0, 1.0), (1.0, 1e-3, 0.2, 0.5), (2.0, 1.0, 0.0, 3.0), (2.0, 1.0, 5.0, 0.0)] {
            let t = secular_root(a * a, b * b, a * u, b * v);
            let f = (a * u / (t + a * a)).powi(2) + (b * v / (t + b * b)).powi(2) - 1.0;
            assert!(f.abs() < 1e-12, "a {a} b {b} u {u} v {v}: F = {f}");
        }
    }
}
