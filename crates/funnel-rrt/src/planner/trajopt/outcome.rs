//! What a solve reports: its status, the switching test at every joint, and the outcome of one
//! schedule with its plan.

use super::schedule::{Schedule, Side};
use crate::plan::Plan;
use clarabel::solver::SolverStatus;

/// What the optimiser found.
#[derive(Clone, Debug, PartialEq)]
pub enum TrajoptStatus {
    /// Solved; the plan satisfies every constraint (re-checked).
    Solved,
    /// No reference exists for this schedule (Clarabel's primal infeasibility certificate),
    /// or no schedule of a search is feasible.
    Infeasible,
    /// The schedule breaks the switch rule or cannot start: nothing was solved.
    Refused(String),
    /// The solver stopped without an answer, or its answer failed the re-check.
    SolverFailed(String),
}

/// The switching test at one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointReport {
    /// The switch step and its plan time.
    pub step: usize,
    /// Plan time of the switch.
    pub time: f64,
    /// The generator before and after (indices into the problem's generators).
    pub from: usize,
    /// The generator after.
    pub to: usize,
    /// [`switching::inclusion_ratio`](crate::switching::inclusion_ratio) of the whole funnels.
    pub inclusion_ratio: f64,
    /// The level bound of the old generator at the joint (`track_levels`).
    pub level_before: f64,
    /// The new generator's level that holds it ([`switching::entry_level`](crate::switching::entry_level)).
    pub level_after: f64,
    /// The level rule passes: `level_after ≤ 1 − margin`.
    pub can_switch: bool,
}

/// The result of one schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajoptOutcome {
    /// The status.
    pub status: TrajoptStatus,
    /// The schedule solved.
    pub schedule: Schedule,
    /// The obstacle sides of the solution (for the obstacles the problem keeps).
    pub sides: Vec<Side>,
    /// Clarabel's solve time summed over the side combinations, seconds.
    pub solve_time: f64,
    /// QPs solved.
    pub qps: usize,
    /// The effort `h Σ|u_k|²` of the solution.
    pub cost: Option<f64>,
    /// The plan, when solved.
    pub plan: Option<Plan>,
    /// The switching test at every joint, when solved.
    pub joints: Vec<JointReport>,
    /// Solved, every generator certified and every joint passing the level rule
    /// (`track_levels`).
    pub certified: bool,
}

/// The status of a QP Clarabel did not solve.
pub(super) fn status_of(s: SolverStatus) -> TrajoptStatus {
    match s {
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => TrajoptStatus::Infeasible,
        other => TrajoptStatus::SolverFailed(format!("Clarabel stopped with {other:?}")),
    }
}
