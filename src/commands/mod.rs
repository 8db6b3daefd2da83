//! One module per subcommand.

pub mod check_plan;
pub mod demo;
pub mod dwell;
pub mod model;
pub mod plan;
pub mod plan_trajopt;
pub mod plan_waypoints;
pub mod reproduce;
pub mod reproduce_library;
pub mod reproduce_planning;
pub mod show;
pub mod synth;
pub mod verify;
