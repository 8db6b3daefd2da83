//! Ellipse against convex polygon, in closed form.
//!
//! Under the whitening map `z = L⁻¹ (y − c)` the ellipse becomes the unit disc and the polygon
//! `P` stays a convex polygon `P' = L⁻¹ (P − c)` (the map is affine and keeps orientation), so
//!
//! `E ∩ P ≠ ∅  ⇔  dist(0, P') ≤ 1  ⇔  0 ∈ P'  or  some edge [zᵢ, zᵢ₊₁] has dist(0, [zᵢ, zᵢ₊₁]) ≤ 1`.
//!
//! The segment distance is decided without square roots or divisions (see
//! `unit_disc_meets_segment`).

use super::{at_most, Ellipse, CONTACT_SLACK};

/// The squared whitened radius up to which a contact is accepted.
pub(crate) const UNIT_LIMIT: f64 = 1.0 + CONTACT_SLACK;

/// True if the unit disc meets the segment `[p, q]`, up to the relative slack: decides
/// `min_{s ∈ [0, 1]} |p + s (q − p)|² ≤ 1 + CONTACT_SLACK`.
///
/// With `e = q − p`: the nearest point is `p` when `p·e ≥ 0`, `q` when `q·e ≤ 0`, and otherwise
/// the foot of the perpendicular, at squared distance `(p × q)² / |e|²`; the last comparison is
/// made as `(p × q)² ≤ (1 + slack) |e|²`. Every comparison is [`at_most`], so a NaN (or an
/// overflow to ∞ − ∞) reports a contact.
#[inline(always)]
pub(crate) fn unit_disc_meets_segment(p: [f64; 2], q: [f64; 2]) -> bool {
    let e = [q[0] - p[0], q[1] - p[1]];
    let pe = p[0] * e[0] + p[1] * e[1];
    let qe = q[0] * e[0] + q[1] * e[1];
    if pe >= 0.0 {
        at_most(p[0] * p[0] + p[1] * p[1], UNIT_LIMIT)
    } else if qe <= 0.0 {
        at_most(q[0] * q[0] + q[1] * q[1], UNIT_LIMIT)
    } else {
        let cross = p[0] * q[1] - p[1] * q[0];
        at_most(cross * cross, UNIT_LIMIT * (e[0] * e[0] + e[1] * e[1]))
    }
}

/// True if the unit disc meets the convex polygon whose vertices, in order, are
/// `vertices(0), …, vertices(n − 1)` (already whitened).
///
/// Every edge is tested (not only those facing the origin), so a sign of `zᵢ × zᵢ₊₁` flipped
/// by rounding cannot hide the nearest edge; the origin is inside when all those cross
/// products have one sign, which accepts either orientation.
#[inline(always)]
pub(crate) fn unit_disc_meets_convex(n: usize, vertex: impl Fn(usize) -> [f64; 2]) -> bool {
    if n == 0 {
        return false;
    }
    let first = vertex(0);
    let mut p = first;
    let (mut min_cross, mut max_cross) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 1..=n {
        let q = if i == n { first } else { vertex(i) };
        if unit_disc_meets_segment(p, q) {
            return true;
        }
        let cross = p[0] * q[1] - p[1] * q[0];
        min_cross = min_cross.min(cross);
        max_cross = max_cross.max(cross);
        p = q;
    }
    // A point or a segment has no interior: its edges said it all.
    n >= 3 && (min_cross >= 0.0 || max_cross <= 0.0)
}

/// True if the ellipse meets the closed convex polygon with the given vertices (in either
/// orientation; the scene's polygons are counter-clockwise).
///
/// Exact up to rounding and conservative: with `zᵢ = L⁻¹ (vᵢ − c)`, the answer is
/// `0 ∈ conv{zᵢ}` or `min_i dist²(0, [zᵢ, zᵢ₊₁]) ≤ 1 + CONTACT_SLACK`, so rounding can only add
/// a contact. The vertices are whitened on the fly (no allocation). Degenerate input is
/// answered for what it is: no vertex is the empty set (`false`), one vertex a point, two a
/// segment. A non-convex vertex list is outside the contract (its edges are still tested, so a
/// crossing edge is found, but a polygon swallowing the ellipse may be missed). A non-finite
/// coordinate reports a contact.
pub fn intersects_polygon(e: &Ellipse, vertices: &[[f64; 2]]) -> bool {
    unit_disc_meets_convex(vertices.len(), |i| e.whiten(vertices[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotated(center: [f64; 2], a: f64, b: f64, angle: f64) -> Ellipse {
        Ellipse::from_axes(center, a, b, angle).unwrap()
    }

    const TRIANGLE: [[f64; 2]; 3] = [[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]];

    #[test]
    fn centre_inside_far_away_and_touching() {
        let unit = |c| Ellipse::disc(c, 1.0).unwrap();
        assert!(intersects_polygon(&unit([1.0, 0.3]), &TRIANGLE), "centre inside");
        assert!(!intersects_polygon(&unit([10.0, 10.0]), &TRIANGLE), "far away");
        // Tangent to the bottom edge from below, and a hair away from it.
        assert!(intersects_polygon(&unit([1.0, -1.0]), &TRIANGLE));
        assert!(!intersects_polygon(&unit([1.0, -1.0 - 1e-6]), &TRIANGLE));
        // Touching the apex (1, 1) from above: the nearest feature is a vertex.
        assert!(intersects_polygon(&unit([1.0, 2.0]), &TRIANGLE));
        assert!(!intersects_polygon(&unit([1.0, 2.0 + 1e-6]), &TRIANGLE));
        // Clockwise order is accepted too.
        let cw = [TRIANGLE[2], TRIANGLE[1], TRIANGLE[0]];
        assert!(intersects_polygon(&Ellipse::disc([1.0, 0.3], 0.01).unwrap(), &cw));
    }

    #[test]
    fn polygon_swallowing_the_ellipse_is_a_contact() {
        let big = [[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]];
        assert!(intersects_polygon(&rotated([0.5, -0.5], 1.0, 1e-3, 0.3), &big));
    }

    #[test]
    fn thin_rotated_ellipse_threads_past_a_vertex() {
        // A needle (semi-axes 2 and 1e-3) along the line y = x − 2.2 passes the corner (2, 0)
        // at distance 0.2/√2 ≈ 0.141 and crosses neither edge at it: no contact. Shifted onto
        // the line y = x − 2 it runs through the corner.
        let needle = rotated([3.0, 0.8], 2.0, 1e-3, std::f64::consts::FRAC_PI_4);
        assert!(!intersects_polygon(&needle, &TRIANGLE));
        let on_corner = rotated([3.0, 1.0], 2.0, 1e-3, std::f64::consts::FRAC_PI_4);
        assert!(intersects_polygon(&on_corner, &TRIANGLE), "axis y = x − 2 runs through (2, 0)");
    }

    #[test]
    fn degenerate_and_non_finite_input() {
        let e = Ellipse::disc([0.0, 0.0], 1.0).unwrap();
        assert!(!intersects_polygon(&e, &[]));
        assert!(intersects_polygon(&e, &[[0.5, 0.5]]));
        assert!(!intersects_polygon(&e, &[[1.5, 0.5]]));
        assert!(intersects_polygon(&e, &[[-2.0, 0.5], [2.0, 0.5]]), "segment across the disc");
        assert!(!intersects_polygon(&e, &[[-2.0, 1.5], [2.0, 1.5]]));
        assert!(intersects_polygon(&e, &[[f64::NAN, 5.0], [6.0, 5.0], [6.0, 6.0]]));
        assert!(intersects_polygon(&e, &[[f64::INFINITY, 5.0], [6.0, 5.0], [6.0, 6.0]]));
        // Finite but overflowing (the edge vector is ∞): a conservative contact, no panic.
        assert!(intersects_polygon(&e, &[[1e308, 5.0], [-1e308, 5.0], [0.0, 1e308]]));
    }
}
