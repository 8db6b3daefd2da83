//! Pictures and logs of a plan: SVG for a quick look, MCAP with Foxglove's schemas for
//! Foxglove Studio and for scripts.
//!
//! Both exporters draw the same [`PlanView`]: the plan, the funnel cross-sections along its
//! reference, optionally the planner's tree and closed-loop runs of the true system.

use crate::collision::Ellipse;
use crate::plan::Plan;

/// What a picture of a plan shows. Positions are world `(x, y)`.
#[derive(Clone, Debug)]
pub struct PlanView<'a> {
    /// The plan (its scene, reference and generators).
    pub plan: &'a Plan,
    /// The funnel's position cross-section at reference samples, `(plan time, ellipse)`, in time order.
    pub sections: Vec<(f64, Ellipse)>,
    /// The reference position at every sample, `(plan time, [x, y])`, in time order.
    pub reference: Vec<(f64, [f64; 2])>,
    /// Edges of the planner's tree as polylines (drawn faint); may be empty.
    pub tree: Vec<Vec<[f64; 2]>>,
    /// Closed-loop runs of the true system, each `(plan time, [x, y])` in time order; may be empty.
    pub runs: Vec<Vec<(f64, [f64; 2])>>,
}
