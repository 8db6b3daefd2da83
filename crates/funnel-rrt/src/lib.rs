//! # funnel-rrt
//!
//! Planning with funnel generators: scenes, the collision layer (funnel cross-sections against
//! obstacles), the funnel-tree RRT, plan files and their export to SVG and MCAP.
//!
//! The planner follows OMPL's separation of roles: a reference space samples admissible
//! references, a propagator integrates the reference model, a validity checker tests funnels
//! against the scene, a goal tests the final funnel, and the planner and the problem definition
//! tie them together. See docs/ARCHITECTURE.md.
#![warn(missing_docs)]

pub mod collision;
pub mod export;
pub mod plan;
pub mod scene;

pub use collision::Ellipse;
pub use plan::{Plan, PlanError, PlanStats, Segment, PLAN_FORMAT};
pub use scene::{Obstacle, Scene, SceneError, Shape};
