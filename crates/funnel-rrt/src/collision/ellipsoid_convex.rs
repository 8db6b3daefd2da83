//! Ellipsoid against the convex hull of points: GJK on the whitened points, certified by a
//! separating plane (see [`super::support3`]).
//!
//! The hull `conv{pᵢ}` has the support map `support(m) = argmaxᵢ m·pᵢ`; under the whitening map
//! it stays the hull of the whitened points, and only the chosen point is whitened. GJK on a
//! polytope ends on the face nearest to the origin, so the direction it proposes is, up to
//! rounding, the exact normal of the separating plane. No facets are needed.

use super::support3::{intersects_support3, Support3};
use super::Ellipsoid;

/// The hull of the points as a support map (a non-empty slice).
pub(crate) struct Hull<'a>(pub(crate) &'a [[f64; 3]]);

impl Support3 for Hull<'_> {
    #[inline]
    fn support_point(&self, m: [f64; 3]) -> [f64; 3] {
        let mut best = self.0[0];
        let mut value = m[0] * best[0] + m[1] * best[1] + m[2] * best[2];
        for &p in &self.0[1..] {
            let v = m[0] * p[0] + m[1] * p[1] + m[2] * p[2];
            if v > value {
                (best, value) = (p, v);
            }
        }
        best
    }

    #[inline]
    fn aabb(&self) -> [f64; 6] {
        // `min`/`max` skip a NaN; a NaN coordinate is caught here instead.
        if !self.0.iter().flatten().all(|x| x.is_finite()) {
            return [f64::NAN; 6];
        }
        self.0.iter().fold(
            [f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY],
            |b, p| [b[0].min(p[0]), b[1].min(p[1]), b[2].min(p[2]), b[3].max(p[0]), b[4].max(p[1]), b[5].max(p[2])],
        )
    }
}

/// True if the ellipsoid meets the convex hull of the points.
///
/// Conservative: a separation is reported only when a plane proves it with the margin of
/// [`super::support3`]; near tangency (a whitened gap below about `5e-8` relative, GJK's
/// stopping tolerance when it stops before reaching the nearest face) the answer may be a contact
/// that is not there, never the reverse. Degenerate input is answered for what it is: no point is
/// the empty set (`false`), one point a point, two a segment, coplanar points a polygon. A
/// non-finite coordinate reports a contact. No allocation.
pub fn intersects_convex(e: &Ellipsoid, points: &[[f64; 3]]) -> bool {
    if points.is_empty() {
        return false;
    }
    intersects_support3(e, &Hull(points))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::ellipsoid;

    const TETRAHEDRON: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]];

    #[test]
    fn touching_a_face_an_edge_and_a_vertex() {
        let s3 = 3.0f64.sqrt();
        let s2 = std::f64::consts::SQRT_2;
        let cases = [
            // Beyond the slanted face x + y + z = 2, over its centroid.
            ([2.0 / 3.0 + 0.5 / s3, 2.0 / 3.0 + 0.5 / s3, 2.0 / 3.0 + 0.5 / s3], [1.0 / s3, 1.0 / s3, 1.0 / s3]),
            // Below the face z = 0.
            ([0.5, 0.5, -0.5], [0.0, 0.0, -1.0]),
            // Beyond the edge from (0, 0, 0) to (2, 0, 0), between its two faces.
            ([1.0, -0.5 / s2, -0.5 / s2], [0.0, -1.0 / s2, -1.0 / s2]),
            // Beyond the vertex (0, 0, 0).
            ([-0.5 / s3, -0.5 / s3, -0.5 / s3], [-1.0 / s3, -1.0 / s3, -1.0 / s3]),
        ];
        for (c, n) in cases {
            assert!(intersects_convex(&Ellipsoid::ball(c, 0.5).unwrap(), &TETRAHEDRON), "tangent at {c:?}");
            let out = [0, 1, 2].map(|i| c[i] + 1e-6 * n[i]);
            assert!(!intersects_convex(&Ellipsoid::ball(out, 0.5).unwrap(), &TETRAHEDRON), "clear at {out:?}");
        }
    }

    #[test]
    fn centre_inside_swallowing_and_a_needle_past_a_vertex() {
        assert!(intersects_convex(&ellipsoid([0.3, 0.3, 0.3], [0.01, 0.01, 1e-3], (0.2, 0.1, 0.0)), &TETRAHEDRON));
        assert!(intersects_convex(&Ellipsoid::ball([0.0; 3], 10.0).unwrap(), &TETRAHEDRON));
        // A needle along (1, 1, 1) passing the vertex (2, 0, 0) at a distance of about 0.1.
        let s3 = 3.0f64.sqrt();
        let s2 = std::f64::consts::SQRT_2;
        let axes = [
            [1.0 / s3, 1.0 / s3, 1.0 / s3],
            [1.0 / s2, -1.0 / s2, 0.0],
            [1.0 / (s2 * s3), 1.0 / (s2 * s3), -2.0 / (s2 * s3)],
        ];
        let past = |offset: f64| {
            // The needle's centre: beyond the vertex, displaced along the second axis.
            let c = [2.0 + offset * axes[1][0], offset * axes[1][1], 0.0];
            Ellipsoid::from_axes([c[0] + axes[0][0], c[1] + axes[0][1], c[2] + axes[0][2]], [2.0, 1e-3, 1e-3], axes)
                .unwrap()
        };
        assert!(!intersects_convex(&past(0.1), &TETRAHEDRON));
        assert!(intersects_convex(&past(0.0), &TETRAHEDRON), "the axis runs through the vertex");
    }

    #[test]
    fn degenerate_and_non_finite_point_sets() {
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert!(!intersects_convex(&e, &[]));
        assert!(intersects_convex(&e, &[[0.5, 0.5, 0.0]]));
        assert!(!intersects_convex(&e, &[[1.5, 0.5, 0.0]]));
        assert!(intersects_convex(&e, &[[-2.0, 0.5, 0.0], [2.0, 0.5, 0.0]]), "segment across the ball");
        assert!(!intersects_convex(&e, &[[-2.0, 1.5, 0.0], [2.0, 1.5, 0.0]]));
        // A flat triangle crossing the ball, and one beside it.
        assert!(intersects_convex(&e, &[[-3.0, -3.0, 0.5], [3.0, -3.0, 0.5], [0.0, 3.0, 0.5]]));
        assert!(!intersects_convex(&e, &[[-3.0, -3.0, 1.5], [3.0, -3.0, 1.5], [0.0, 3.0, 1.5]]));
        assert!(intersects_convex(&e, &[[f64::NAN, 5.0, 0.0], [6.0, 5.0, 0.0], [6.0, 6.0, 0.0], [6.0, 6.0, 1.0]]));
        assert!(intersects_convex(&e, &[[f64::INFINITY, 5.0, 0.0], [6.0, 5.0, 0.0], [6.0, 6.0, 1.0]]));
        // Finite but overflowing: conservative, no panic.
        assert!(intersects_convex(&e, &[[1e308, 5.0, 0.0], [-1e308, 5.0, 0.0], [0.0, 1e308, 0.0], [0.0, 0.0, 1e308]]));
    }
}
