//! Planning from Python: `Scene`, `Plan`, `PlanOutcome`, `CheckReport`, `plan`, `plan_many`, `optimize`,
//! `TrajoptResult`, `plan_waypoints` and `WaypointResult` (docs/GUIDE.md §5), over `funnel_rrt`
//! exactly as the `funnel plan` and `funnel check-plan` commands use it.
//!
//! * [`scene`]: the scene file, validated on every construction;
//! * [`plan`]: the plan file, its reference as arrays, its cross-sections, its re-check and
//!   its pictures;
//! * [`planner`]: the funnel-tree RRT without the GIL, stopped by Ctrl-C;
//! * [`check`]: the re-check's report;
//! * [`optimize`]: trajectory optimisation for linear reference models (`coords` scenes);
//! * [`waypoints`]: the waypoint planner with backward chaining (scenes with `waypoints`);
//! * [`args`]: arguments read by hand, so that every wrong one is a `FunnelError`.

mod args;
mod check;
mod optimize;
mod plan;
mod planner;
mod scene;
mod waypoints;

use pyo3::prelude::*;

/// Adds the planning classes and functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::Scene>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<planner::PlanOutcome>()?;
    m.add_class::<planner::Planner>()?;
    m.add_class::<check::CheckReport>()?;
    m.add_function(wrap_pyfunction!(planner::plan, m)?)?;
    m.add_function(wrap_pyfunction!(planner::plan_many, m)?)?;
    m.add_class::<optimize::TrajoptResult>()?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_class::<waypoints::WaypointResult>()?;
    m.add_function(wrap_pyfunction!(waypoints::plan_waypoints, m)?)?;
    Ok(())
}
