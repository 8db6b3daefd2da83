//! Ellipsoid against vertical cylinder: GJK on the whitened cylinder, certified by a separating
//! plane (see [`super::support3`]).
//!
//! The cylinder `C = { y : |(y₀, y₁) − p| ≤ r, z₀ ≤ y₂ ≤ z₁ }` has the support map
//! `support_C(m) = (p + r m_xy / |m_xy|, z₁ if m₂ > 0 else z₀)` (`m_xy = (m₀, m₁)`; for `m_xy = 0`
//! the axis point), which the whitening map carries over as
//! `support_{T(C)}(d) = T(support_C(L⁻ᵀ d))`: the image of a cylinder under an affine map is an
//! oblique elliptic cylinder, for which no closed form is as simple as the support map.

use super::support3::{intersects_support3, Support3};
use super::Ellipsoid;

/// The vertical cylinder as a support map.
pub(crate) struct Cylinder {
    pub(crate) center: [f64; 2],
    pub(crate) radius: f64,
    pub(crate) z: [f64; 2],
}

impl Support3 for Cylinder {
    #[inline]
    fn support_point(&self, m: [f64; 3]) -> [f64; 3] {
        let len = m[0].hypot(m[1]);
        let (x, y) = if len > 0.0 {
            (self.center[0] + self.radius * m[0] / len, self.center[1] + self.radius * m[1] / len)
        } else {
            (self.center[0], self.center[1])
        };
        [x, y, if m[2] > 0.0 { self.z[1] } else { self.z[0] }]
    }

    #[inline]
    fn aabb(&self) -> [f64; 6] {
        let (c, r) = (self.center, self.radius);
        [c[0] - r, c[1] - r, self.z[0], c[0] + r, c[1] + r, self.z[1]]
    }
}

/// True if the ellipsoid meets the closed vertical cylinder with the given axis point
/// `center = [x, y]`, radius and height range `z = [z₀, z₁]`.
///
/// Conservative: a separation is reported only when a plane proves it with the margin of
/// [`super::support3`]; near tangency (a whitened gap below about `5e-8` relative, GJK's
/// tolerance) the answer may be a contact that is not there, never the reverse. A negative
/// radius is taken as 0 (the cylinder is its axis segment); a non-finite number, or `z₀ > z₁`,
/// reports a contact. No allocation.
pub fn intersects_cylinder(e: &Ellipsoid, center: [f64; 2], radius: f64, z: [f64; 2]) -> bool {
    intersects_support3(e, &Cylinder { center, radius: radius.max(0.0), z })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::ellipsoid;

    #[test]
    fn touching_the_side_the_caps_and_the_rim() {
        let (center, r, z) = ([1.0, -1.0], 0.5, [0.0, 2.0]);
        // Balls of radius 0.3 tangent to the side, the top cap and the rim, then 1e-6 away.
        let s2 = std::f64::consts::SQRT_2;
        let cases = [
            ([1.8, -1.0, 1.0], [1.0, 0.0, 0.0]),
            ([1.2, -0.9, 2.3], [0.0, 0.0, 1.0]),
            ([1.0, -1.0, -0.3], [0.0, 0.0, -1.0]),
            ([1.0 + 0.5 + 0.3 / s2, -1.0, 2.0 + 0.3 / s2], [1.0 / s2, 0.0, 1.0 / s2]),
        ];
        for (c, n) in cases {
            assert!(intersects_cylinder(&Ellipsoid::ball(c, 0.3).unwrap(), center, r, z), "tangent at {c:?}");
            let out = [0, 1, 2].map(|i| c[i] + 1e-6 * n[i]);
            assert!(!intersects_cylinder(&Ellipsoid::ball(out, 0.3).unwrap(), center, r, z), "clear at {out:?}");
        }
    }

    #[test]
    fn a_thin_tilted_ellipsoid_across_the_cap() {
        // A flat disc-like ellipsoid tilted over the top cap: it reaches down to the cap only
        // off the axis.
        let e = ellipsoid([0.0, 0.0, 1.3], [1.0, 1.0, 1e-2], (0.0, 0.4, 0.0));
        let reach = e.half_widths()[2];
        assert!(intersects_cylinder(&e, [0.0, 0.0], 1.0, [-1.0, 1.3 - reach + 1e-6]));
        assert!(!intersects_cylinder(&e, [0.0, 0.0], 1.0, [-1.0, 1.3 - reach - 1e-5]));
        // Through the cylinder: the centre is inside.
        assert!(intersects_cylinder(&e, [0.0, 0.0], 0.1, [1.0, 2.0]));
        // Swallowed: the cylinder inside the ellipsoid.
        let big = Ellipsoid::ball([0.0; 3], 10.0).unwrap();
        assert!(intersects_cylinder(&big, [1.0, 1.0], 0.1, [0.0, 0.1]));
    }

    #[test]
    fn degenerate_and_non_finite_cylinders() {
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert!(intersects_cylinder(&e, [f64::NAN, 0.0], 1.0, [0.0, 1.0]));
        assert!(intersects_cylinder(&e, [3.0, 0.0], f64::INFINITY, [0.0, 1.0]));
        assert!(intersects_cylinder(&e, [3.0, 0.0], 1.0, [1.0, 0.0]), "inverted z range");
        // Radius 0 (or negative): the axis segment.
        assert!(intersects_cylinder(&e, [0.5, 0.0], -1.0, [-5.0, 5.0]));
        assert!(!intersects_cylinder(&e, [1.5, 0.0], 0.0, [-5.0, 5.0]));
    }
}
