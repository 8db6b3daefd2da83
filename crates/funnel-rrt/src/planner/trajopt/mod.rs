//! Trajectory optimisation for linear reference models: for a given sequence of generators
//! and given switch steps, one convex QP (solved by Clarabel) gives the reference of least
//! effort whose funnels avoid the scene's obstacles and end in the goal; a search over switch
//! steps and over short sequences ([`search`]) picks the schedule (the paper's pendulum
//! "evasive manoeuvre": a combinatorial search over funnel orders, then one optimisation).
//!
//! The scene lives in state coordinates over time: `coords = ["t", state]` (see
//! [`crate::scene::Scene::coords`]); obstacles and the goal are boxes in `(t, x_i)`.
//!
//! # The QP
//!
//! Variables `x_0 … x_N` (reference states) and `u_0 … u_{N−1}` (reference inputs, each held
//! over its step of length `h`). With `g(k)` the generator of step `k`:
//!
//! * `x_0 = x_start` (the reference starts at the true start, so the true state starts at the
//!   funnel's centre), `x_{k+1} = Φ x_k + Γ u_k` (the exact zero-order-hold discretisation of
//!   [`crate::model::linear`]);
//! * `u_k` in `g(k)`'s input bounds; `x_k` inside the region of every generator it touches —
//!   `g(k−1)` and `g(k)`, so both at a switch step — tightened by the **between-samples
//!   margin** `m_i = (h²/8)·M_i`, `M_i ≥ |ẍ_i| = |(A²x + ABu)_i|` over the region box: a `C²`
//!   function whose second derivative is bounded by `M` deviates from the chord between its
//!   end values by at most `M s(h−s)/2 ≤ M h²/8`, so the continuous reference stays in the
//!   region between samples too (for the pendulum: `m_θ = h²·ū/8`, `m_ω = 0`);
//! * the **funnel interval** of the plane's state `x_i`: the true `x_i` lies in
//!   `x_{r,i} + [c − w, c + w]`, `(c, w²)` the projection (`FunnelEvaluator::project`) of
//!   `{V̂ ≤ β}` onto the error `e_i` (a fixed interval: `V̂` must not depend on the reference);
//!   at a switch sample the hull of both generators' intervals. It is grown by the **swept
//!   margin** `δ = (h/2)·r̄_i`, `r̄_i ≥ |ẋ_i| = |(Ax + Bu)_i|` over the regions of the
//!   generators at that sample (for the pendulum `δ = (h/2)·max|ω_r|`). Every time `t` of the
//!   plan is within `h/2` of a sample `t_k`, where `|x_{r,i}(t) − x_{r,i}(t_k)| ≤ r̄_i h/2 = δ`;
//!   so if an obstacle present at `t` is present somewhere in `[t_k − h/2, t_k + h/2]`, and
//!   the constraint of sample `k` holds with `δ`, the continuous funnel clears the obstacle
//!   at `t`. Each obstacle present within half a step of sample `k` adds
//!   `x_{k,i} + c − w − δ ≥ y_max` (the funnel passes **above**) or
//!   `x_{k,i} + c + w + δ ≤ y_min` (**below**); the workspace's `y` range bounds the interval
//!   the same way at every sample;
//! * the final interval `x_{N,i} + [c − w, c + w]` inside the goal's `y` range, with
//!   `t_N = N h` in the goal's `t` range (the problem picks the first such `N`).
//!
//! Every inequality is tightened by [`CONSTRAINT_MARGIN`] so that the solver's residuals
//! (Clarabel stops at `1e-8` relative) cannot make an accepted plan violate one; the returned
//! plan's states are re-propagated with `Φ, Γ` from `x_0` and every constraint is re-checked
//! with no tolerance before it is reported as solved (`TrajoptProblem::violations`).
//!
//! The objective is the effort `h Σ_k |u_k|²` (the integral of `|u_r|²` along the plan): it
//! is strictly convex in the inputs, so the QP has one solution, smooth and with the least
//! control authority used up — what is left is margin for the funnel's feedback.
//!
//! # Obstacle sides
//!
//! A QP needs each obstacle's side fixed. Per obstacle, only the sides that some generator's
//! region and the workspace admit are kept (a box reaching to `y = −10` leaves "above"
//! only); the QP is solved for every combination of the kept sides when there are at most
//! [`MAX_SIDE_COMBINATIONS`], and the cheapest feasible one wins; beyond that, each obstacle
//! gets the side the obstacle-free solution lies on (its mean over the obstacle's window).
//!
//! # Switching
//!
//! At each joint the existing rule [`crate::switching::can_switch`] (the old funnel inside the
//! new one at the joint's reference) is evaluated and reported ([`JointReport`]); a plan is
//! [`TrajoptOutcome::certified`] only if every generator is certified and every joint passes.
//! For two fixed funnels the rule cannot hold both ways, so a plan A → B → A is never certified
//! by it; the sound rule for switching back (a dwell time in B) belongs to [`SwitchRule`], the
//! one place where constraints between switch steps are imposed (today: a minimum dwell of
//! `D` steps between switches).

mod dwell;
mod outcome;
mod problem;
mod qp;
mod recheck;
mod schedule;
pub mod search;
mod solve;

pub use outcome::{JointReport, TrajoptOutcome, TrajoptStatus};
pub use problem::TrajoptProblem;
pub use schedule::{Schedule, Side, SwitchRule, TrajoptOptions};
pub use search::{search_sequences, search_switch_times, SearchOutcome};

/// How far inside every inequality the QP's solution is asked to be (absolute, in the units of
/// the constraint): a hundred times Clarabel's `1e-8` stopping tolerances.
pub const CONSTRAINT_MARGIN: f64 = 1e-6;

/// The most steps `N` of one trajectory-optimisation problem.
pub const MAX_TRAJOPT_STEPS: usize = 100_000;

/// The most obstacle-side combinations solved per schedule.
pub const MAX_SIDE_COMBINATIONS: usize = 8;
