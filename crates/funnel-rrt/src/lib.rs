//! # funnel-rrt
//!
//! Planning with funnel generators (DESIGN §3.6). This crate starts with the scene format of
//! DESIGN §4.3 — workspace bounds, obstacles, start state and goal region — as plain data with
//! validation; the collision queries, the funnel-tree RRT, the waypoint planner and trajectory
//! optimisation build on it.
#![warn(missing_docs)]

pub mod scene;

pub use scene::{Obstacle, Scene, SceneError, Shape};
