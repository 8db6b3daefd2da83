//! # funnel-rrt
//!
//! Planning with funnel generators: scenes, the collision layer (funnel cross-sections against
//! obstacles), the funnel-tree RRT, plan files and their export to SVG and MCAP.
//!
//! The planner follows OMPL's separation of roles: a reference space samples admissible
//! references, a propagator integrates the reference model, a validity checker tests funnels
//! against the scene, a goal tests the final funnel, and the planner and the problem definition
//! tie them together. See docs/ARCHITECTURE.md.
//!
//! **What to use.** The crate root re-exports the API of a planning user:
//! * a [`Scene`] ([`Obstacle`], [`Shape`]; [`SceneError`]) and generators go in, or a 3D scene:
//!   a [`SpatialScene`] of [`Obstacle3`] and [`Shape3`] ([`AnyScene`] reads either);
//!   [`plan_scene`] / [`ScenePlanner`] chooses the planner ([`PlannerKind`]) and plans, with
//!   [`SceneOptions`]; [`Problem`] (in space [`SpatialProblem`]) and [`plan()`] are the RRT
//!   itself, one for both dimensions ([`geometry::Geometry`]), [`search_sequences`] and
//!   [`search_switch_times`] trajectory optimisation;
//! * a [`Plan`] comes out ([`Segment`], [`PlanStats`], the file format [`PLAN_FORMAT`];
//!   [`PlanError`]; a plan in space is a [`SpatialPlan`], [`AnyPlan`] reads either);
//!   [`check_plan`] re-checks it ([`CheckOptions`], [`CheckReport`]), [`check_spatial_plan`] a
//!   plan in space, [`check_any_plan`] either;
//! * [`ReferenceModel`] is how a planner sees a system, [`for_generators`] picks the model of
//!   a system (the car, linear, general: [`model`]).
//!
//! The modules hold the rest for those who build on the pieces: [`collision`] (queries of a
//! funnel's cross-section against shapes, grouped by kind), [`export`] (SVG and MCAP),
//! [`switching`] and [`shell_ladder`] (when a change of generator is sound), [`validity`],
//! [`goal`], [`section`] (a generator's cross-section in the position plane); in space
//! [`section3`] (the cross-section on the three position states, an [`Ellipsoid`]),
//! [`validity3`] and [`goal3`]; [`geometry`] ties each dimension's pieces together for the
//! planner.
#![warn(missing_docs)]

// Clarabel (the trajectory optimiser's QP) is built with its SDP support, which calls LAPACK:
// funnel-blas links the system's OpenBLAS.
extern crate funnel_blas;

pub mod check;
pub mod collision;
pub mod export;
pub mod geometry;
pub mod goal;
pub mod goal3;
pub mod model;
pub mod plan;
pub mod planner;
pub mod problem;
mod reference_box;
pub mod scene;
pub mod section;
pub mod section3;
pub mod shell_ladder;
pub mod switching;
pub mod validity;
pub mod validity3;

pub use check::{check_any_plan, check_plan, check_spatial_plan, CheckOptions, CheckReport};
pub use collision::{Ellipse, Ellipsoid};
pub use model::{for_generators, ModelError, ReferenceModel};
pub use plan::{AnyPlan, Plan, PlanError, PlanStats, Segment, SpatialPlan, PLAN_FORMAT};
pub use planner::trajopt::{
    search_sequences, search_switch_times, Schedule, SearchOutcome, SwitchRule, TrajoptOptions, TrajoptOutcome,
    TrajoptProblem, TrajoptStatus,
};
pub use planner::{
    plan, plan_scene, PlanOutcome, PlannerKind, PlannerOptions, SceneOptions, SceneOutcome, ScenePlanner,
};
pub use problem::{PlanningError, Problem, ProblemOptions, SpatialProblem};
pub use scene::{AnyScene, Coord, Obstacle, Obstacle3, Scene, SceneError, Shape, Shape3, SpatialScene};
