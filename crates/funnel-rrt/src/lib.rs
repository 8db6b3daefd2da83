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

// Clarabel (the trajectory optimiser's QP) is built with its SDP support, which calls LAPACK:
// funnel-blas links the system's OpenBLAS.
extern crate funnel_blas;

pub mod check;
pub mod collision;
pub mod export;
pub mod goal;
pub mod model;
pub mod plan;
pub mod planner;
pub mod problem;
mod reference_box;
pub mod scene;
pub mod section;
pub mod shell_ladder;
pub mod switching;
pub mod validity;

pub use check::{check_plan, CheckOptions, CheckReport};
pub use collision::Ellipse;
pub use plan::{Plan, PlanError, PlanStats, Segment, PLAN_FORMAT};
pub use planner::trajopt::{
    search_sequences, search_switch_times, Schedule, SearchOutcome, SwitchRule, TrajoptOptions, TrajoptOutcome,
    TrajoptProblem, TrajoptStatus,
};
pub use planner::{
    plan, plan_scene, PlanOutcome, PlannerKind, PlannerOptions, SceneOptions, SceneOutcome, ScenePlanner,
};
pub use problem::{PlanningError, Problem, ProblemOptions};
pub use scene::{Coord, Obstacle, Scene, SceneError, Shape};
