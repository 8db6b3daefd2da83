//! Funnel against scene: the collision layer.
//!
//! Shapes are plain data ([`Ellipse`], the scene's [`crate::Shape`]); queries are free functions
//! grouped by kind, one pair of shapes per file. Every test is exact or conservative: it may
//! report a contact that is not there by a rounding margin, never miss one.
//!
//! - intersection (the ellipse meets an obstacle): [`intersects_box`], [`intersects_polygon`],
//!   [`intersects_disc`], dispatched by [`intersects_shape`];
//! - containment (the ellipse lies inside the workspace or the goal): [`inside_box`],
//!   [`inside_polygon`], [`inside_disc`], dispatched by [`inside_shape`];
//! - the broad phase over a scene's obstacles: [`ObstacleIndex`];
//! - parry's GJK on the whitened shapes, kept only as the benchmark's reference:
//!   [`intersects_box_gjk`].
//!
//! Non-finite input never panics: the intersection tests answer `true` (a contact), the
//! containment tests `false` (not inside), so a NaN can only make a funnel look worse.

pub mod broad;
pub mod containment;
pub mod ellipse;
pub mod ellipse_box;
pub mod ellipse_disc;
pub mod ellipse_polygon;
pub mod gjk;
pub mod shape;

pub use broad::ObstacleIndex;
pub use containment::{inside_box, inside_disc, inside_polygon, inside_shape};
pub use ellipse::Ellipse;
pub use ellipse_box::intersects_box;
pub use ellipse_disc::intersects_disc;
pub use ellipse_polygon::intersects_polygon;
pub use gjk::{intersects_box_gjk, intersects_box_gjk_support_map};
pub use shape::intersects_shape;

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
