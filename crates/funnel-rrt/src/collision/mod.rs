//! Funnel against scene: the collision layer, in the plane and in space.
//!
//! Shapes are plain data ([`Ellipse`] and [`Ellipsoid`], the scene's [`crate::Shape`] and
//! [`crate::Shape3`]); queries are free functions grouped by kind, one pair of shapes per file.
//! Every test is exact or conservative: it may report a contact that is not there by a rounding
//! margin, never miss one.
//!
//! In the plane (an ellipse, the cross-section of a planar funnel):
//!
//! - intersection (the ellipse meets an obstacle): [`intersects_box`], [`intersects_polygon`],
//!   [`intersects_disc`], dispatched by [`intersects_shape`];
//! - containment (the ellipse lies inside the workspace or the goal): [`inside_box`],
//!   [`inside_polygon`], [`inside_disc`], dispatched by [`inside_shape`];
//! - the broad phase over a scene's obstacles: [`ObstacleIndex`];
//! - parry's GJK on the whitened shapes, kept only as the benchmark's reference:
//!   [`intersects_box_gjk`].
//!
//! In space (an ellipsoid, tested in its whitened frame, where it is the unit ball):
//!
//! - intersection: [`intersects_box3`] (closed form over the box's faces),
//!   [`intersects_sphere`] (the secular equation, certified by a separating direction),
//!   [`intersects_cylinder`] and [`intersects_convex`] (parry3d's GJK on the whitened support
//!   map, a separation reported only when a separating plane proves it: [`support3`], whose
//!   [`intersects_support3`] takes any [`Support3`] shape), dispatched by [`intersects_shape3`];
//! - containment: [`inside_box3`] (exact), [`inside_sphere`] and [`inside_cylinder`] (sound),
//!   dispatched by [`inside_shape3`];
//! - the broad phase: [`ObstacleIndex3`].
//!
//! Non-finite input never panics: the intersection tests answer `true` (a contact), the
//! containment tests `false` (not inside), so a NaN can only make a funnel look worse.

pub mod broad;
pub mod broad3;
pub mod containment;
pub mod containment3;
pub mod ellipse;
pub mod ellipse_box;
pub mod ellipse_disc;
pub mod ellipse_polygon;
pub mod ellipsoid;
pub mod ellipsoid_box;
pub mod ellipsoid_convex;
pub mod ellipsoid_cylinder;
pub mod ellipsoid_sphere;
pub mod gjk;
pub mod shape;
pub mod shape3;
pub mod support3;

pub use broad::ObstacleIndex;
pub use broad3::ObstacleIndex3;
pub use containment::{inside_box, inside_disc, inside_polygon, inside_shape};
pub use containment3::{inside_box3, inside_cylinder, inside_shape3, inside_sphere};
pub use ellipse::Ellipse;
pub use ellipse_box::intersects_box;
pub use ellipse_disc::intersects_disc;
pub use ellipse_polygon::intersects_polygon;
pub use ellipsoid::Ellipsoid;
pub use ellipsoid_box::intersects_box3;
pub use ellipsoid_convex::intersects_convex;
pub use ellipsoid_cylinder::intersects_cylinder;
pub use ellipsoid_sphere::intersects_sphere;
pub use gjk::{intersects_box_gjk, intersects_box_gjk_support_map};
pub use shape::intersects_shape;
pub use shape3::intersects_shape3;
pub use support3::{intersects_support3, Support3};

/// The relative slack of every decision: a contact is accepted when it holds up to a factor
/// `1 + CONTACT_SLACK` (containment is refused unless it holds with that margin).
///
/// The whitening map comes from a Cholesky factor of `Σ`, accurate to about `ε κ(Σ)` relative
/// (`2e-10` for an axis ratio of `1e3`, `κ = 1e6`); the dot products add `ε` times the ratio of
/// the coordinates to the ellipse's size. For the sizes and aspect ratios of a scene `1e-9`
/// covers both, so rounding can only turn a near miss into a reported contact, never the
/// reverse; beyond an axis ratio of about `3e3` the margin thins out.
pub const CONTACT_SLACK: f64 = 1e-9;

/// `value ≤ limit`, also when the comparison is undecidable (a NaN from non-finite input or an
/// overflow): the comparison every contact test ends with, so that such input reports a contact.
#[inline(always)]
pub(crate) fn at_most(value: f64, limit: f64) -> bool {
    !matches!(value.partial_cmp(&limit), Some(std::cmp::Ordering::Greater))
}

/// Helpers of the 3D unit tests.
#[cfg(test)]
pub(crate) mod testing {
    use super::Ellipsoid;

    /// The rotation `R = R_z(yaw) R_y(pitch) R_x(roll)` as three orthonormal rows: row `i` is
    /// `R eᵢ`, the direction [`Ellipsoid::from_axes`] gives semi-axis `i`.
    pub(crate) fn rotation(yaw: f64, pitch: f64, roll: f64) -> [[f64; 3]; 3] {
        let (sz, cz) = yaw.sin_cos();
        let (sy, cy) = pitch.sin_cos();
        let (sx, cx) = roll.sin_cos();
        let r = [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx],
        ];
        [[r[0][0], r[1][0], r[2][0]], [r[0][1], r[1][1], r[2][1]], [r[0][2], r[1][2], r[2][2]]]
    }

    /// The ellipsoid with the given semi-axes along the rows of `rotation(angles)`.
    pub(crate) fn ellipsoid(center: [f64; 3], semi_axes: [f64; 3], angles: (f64, f64, f64)) -> Ellipsoid {
        Ellipsoid::from_axes(center, semi_axes, rotation(angles.0, angles.1, angles.2)).expect("a valid ellipsoid")
    }

    /// Point `k` of `n` on the unit sphere, spread by the golden-angle spiral.
    pub(crate) fn sphere_point(k: usize, n: usize) -> [f64; 3] {
        let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let t = k as f64 * 2.399_963_229_728_653;
        [r * t.cos(), r * t.sin(), z]
    }
}
