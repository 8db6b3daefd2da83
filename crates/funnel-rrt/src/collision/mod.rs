//! Funnel against scene: the collision layer.
//!
//! Shapes are plain data ([`Ellipse`], the scene's [`crate::Shape`]); queries are free functions
//! grouped by kind, one pair of shapes per file. Every test is exact or conservative: it may
//! report a contact that is not there by a rounding margin, never miss one.

pub mod ellipse;

pub use ellipse::Ellipse;
