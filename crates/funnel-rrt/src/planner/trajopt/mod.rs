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
mod qp;
pub mod search;

use crate::model::{Discretisation, LinearModel};
use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
use crate::problem::PlanningError;
use crate::reference_box::ReferenceBox;
use crate::scene::{Coord, Scene, Shape};
use crate::switching;
use clarabel::solver::SolverStatus;
use funnel_core::{ErrorMapKind, FunnelEvaluator, FunnelGenerator, System};
use std::time::Instant;

pub use search::{search_sequences, search_switch_times, SearchOutcome};

/// How far inside every inequality the QP's solution is asked to be (absolute, in the units of
/// the constraint): a hundred times Clarabel's `1e-8` stopping tolerances.
pub const CONSTRAINT_MARGIN: f64 = 1e-6;

/// The most obstacle-side combinations solved per schedule.
pub const MAX_SIDE_COMBINATIONS: usize = 8;

/// Options of the trajectory optimiser.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajoptOptions {
    /// The step `h`, seconds.
    pub dt: f64,
    /// The number of steps `N`; default: the first `N` with `N h` in the goal's time range.
    pub steps: Option<usize>,
    /// Rules on the switch steps.
    pub switch_rule: SwitchRule,
    /// Spacing of the coarse grid of switch steps in the search; default `max(1, N/20)`.
    pub coarse_stride: Option<usize>,
}

impl Default for TrajoptOptions {
    fn default() -> Self {
        Self { dt: 0.05, steps: None, switch_rule: SwitchRule::default(), coarse_stride: None }
    }
}

/// Constraints between switch steps: the hook where the rule for switching back (a dwell time
/// in the new generator before the next switch) is imposed. Today: consecutive switch steps
/// (and the first one, counted from the start) at least `min_dwell_steps` apart.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SwitchRule {
    /// The least number of steps between two switches, `D` (0: no constraint).
    pub min_dwell_steps: usize,
}

impl SwitchRule {
    /// Whether the switch steps of a schedule over `n_steps` steps obey the rule; why not.
    pub fn admits(&self, switch_steps: &[usize], n_steps: usize) -> Result<(), String> {
        let mut prev = 0;
        for (j, &s) in switch_steps.iter().enumerate() {
            if s == 0 || s >= n_steps || (j > 0 && s <= prev) {
                return Err(format!(
                    "switch steps {switch_steps:?} must be increasing and inside 1..{n_steps} (a stretch has at least one step)"
                ));
            }
            if j > 0 && s - prev < self.min_dwell_steps {
                return Err(format!(
                    "switch steps {prev} and {s} are {} steps apart; the rule asks for at least {}",
                    s - prev,
                    self.min_dwell_steps
                ));
            }
            prev = s;
        }
        Ok(())
    }
}

/// A schedule: which generators, in order, and the steps where each stretch after the first
/// begins.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// Generator indices, in order (no two consecutive equal).
    pub sequence: Vec<usize>,
    /// `sequence.len() − 1` increasing switch steps in `1..N`.
    pub switch_steps: Vec<usize>,
}

/// The side of an obstacle the funnel passes on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Above its `y` range.
    Above,
    /// Below its `y` range.
    Below,
}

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
    /// [`switching::inclusion_ratio`] of the whole funnels.
    pub inclusion_ratio: f64,
    /// The level bound of the old generator at the joint (`track_levels`).
    pub level_before: f64,
    /// The new generator's level that holds it ([`switching::entry_level`]).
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

/// Bounds of one generator in the QP's terms.
#[derive(Clone, Debug)]
pub(crate) struct Limits {
    state_lo: Vec<f64>,
    state_hi: Vec<f64>,
    input_lo: Vec<f64>,
    input_hi: Vec<f64>,
    /// `(h²/8) M_i` per state restricted by the region (0 for the others).
    between_samples: Vec<f64>,
    /// `(h²/8) M_i` per state (`∞` where the region does not bound `ẍ_i`): how far the
    /// reference leaves the chord between samples, for the dwell boxes and the level rule.
    chord: Vec<f64>,
    /// `r̄ ≥ |ẋ_c|` of the plane's state over the region.
    rate: f64,
    /// The funnel interval's offsets `c − w`, `c + w` in the plane's state.
    off_lo: f64,
    off_hi: f64,
}

/// An obstacle of the plane as the QP sees it: present on `[t0, t1]`, covering `[lo, hi]`.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    t0: f64,
    t1: f64,
    lo: f64,
    hi: f64,
}

impl Band {
    fn active_near(&self, t: f64, half: f64) -> bool {
        self.t0 <= t + half && t - half <= self.t1
    }
}

/// The padding of sample `k`.
pub(crate) struct Pad {
    lo: f64,
    hi: f64,
    delta: f64,
}

/// A trajectory-optimisation problem: a scene in `(t, state)` coordinates and generators of a
/// linear reference model, checked.
#[derive(Debug)]
pub struct TrajoptProblem {
    /// The scene.
    pub scene: Scene,
    /// The generators.
    pub generators: Vec<FunnelGenerator>,
    /// Their evaluators.
    pub evaluators: Vec<FunnelEvaluator>,
    /// The system.
    pub system: System,
    /// The reference model.
    pub model: LinearModel,
    /// Its discretisation at the step.
    pub disc: Discretisation,
    /// The step `h`.
    pub h: f64,
    /// The number of steps `N`.
    pub n_steps: usize,
    /// The index of the plane's state.
    pub coord: usize,
    /// The start (the true start, which is also the reference's start).
    pub start: Vec<f64>,
    /// The goal's `y` range.
    pub goal: [f64; 2],
    pub(crate) obstacles: Vec<Band>,
    pub(crate) limits: Vec<Limits>,
    /// The sides each kept obstacle admits.
    pub(crate) side_options: Vec<Vec<Side>>,
    constraint_margin: f64,
}

/// `max |Σ_j r_j v_j|` over `v_j ∈ [lo_j, hi_j]`, as `Σ |r_j| max(|lo_j|, |hi_j|)` (∞ if an
/// unbounded variable has a non-zero coefficient).
fn abs_bound(coef: impl Iterator<Item = f64>, lo: &[f64], hi: &[f64]) -> f64 {
    coef.zip(lo.iter().zip(hi)).map(|(r, (l, h))| if r == 0.0 { 0.0 } else { r.abs() * l.abs().max(h.abs()) }).sum()
}

impl TrajoptProblem {
    /// Checks the scene and the generators and builds the problem. Refuses, with the reason: a
    /// scene without `coords` or whose first coordinate is not time, obstacles or a goal that
    /// are not boxes, a nonlinear reference model, generators of different systems, not
    /// certified, time-varying, with another error map than `difference` or with `V̂`
    /// depending on the reference, a goal no step count reaches.
    pub fn new(scene: Scene, generators: Vec<FunnelGenerator>, opts: &TrajoptOptions) -> Result<Self, PlanningError> {
        scene.validate()?;
        if generators.is_empty() {
            return Err(PlanningError::Unsupported("trajectory optimisation needs at least one generator".into()));
        }
        crate::planner::positive("dt", opts.dt)?;
        let gen_err = |i: usize, g: &FunnelGenerator, m: String| PlanningError::Generator {
            index: i,
            name: g.name.clone(),
            message: m,
        };
        let system = generators[0].system().map_err(|e| gen_err(0, &generators[0], e.to_string()))?;
        let coords = scene.resolve_coords(&system.states)?.ok_or_else(|| {
            PlanningError::Unsupported(
                "trajectory optimisation plans in state coordinates: the scene needs `coords`, e.g. [\"t\", \"theta\"] (without it, its obstacles are in the position plane)".into(),
            )
        })?;
        let coord = match coords {
            [Coord::Time, Coord::State(i)] => i,
            _ => {
                return Err(PlanningError::Unsupported(format!(
                    "trajectory optimisation needs coords [\"t\", state]; the scene has {:?}",
                    scene.coords.as_ref().expect("resolved")
                )))
            }
        };
        // The reference model the planners share; trajectory optimisation needs it linear.
        let reference = crate::model::for_generators(&system, &generators)?;
        let model = match reference.linear() {
            Some(m) => m.clone(),
            None => {
                let why = LinearModel::detect(&system).err().unwrap_or_default();
                return Err(PlanningError::Unsupported(format!(
                    "trajectory optimisation needs a linear reference model; `{}` has a {} one: {why}",
                    system.name,
                    reference.kind()
                )));
            }
        };
        let (n, m) = (model.n(), model.m());
        // The goal: a box whose time range holds some N h.
        let Shape::Box(gb) = scene.goal else {
            return Err(PlanningError::Goal(format!(
                "trajectory optimisation needs a box goal in (t, {}), got {:?}",
                system.states[coord], scene.goal
            )));
        };
        let h = opts.dt;
        let n_steps = match opts.steps {
            Some(s) => s,
            None => (gb[0] / h - 1e-9).ceil().max(1.0) as usize,
        };
        let t_end = n_steps as f64 * h;
        if n_steps == 0 || t_end < gb[0] - 1e-9 || t_end > gb[2] + 1e-9 {
            return Err(PlanningError::Goal(format!(
                "the plan ends at t = {t_end} ({n_steps} steps of {h} s), outside the goal's time range [{}, {}]",
                gb[0], gb[2]
            )));
        }
        if scene.workspace[0] > 0.0 || scene.workspace[2] < t_end {
            return Err(PlanningError::Goal(format!(
                "the plan's time span [0, {t_end}] is not inside the workspace's [{}, {}]",
                scene.workspace[0], scene.workspace[2]
            )));
        }
        let mut obstacles = Vec::new();
        for (j, o) in scene.obstacles.iter().enumerate() {
            let Shape::Box(b) = o.shape else {
                return Err(PlanningError::Unsupported(format!(
                    "obstacle {j}: trajectory optimisation handles boxes in (t, {}) only",
                    system.states[coord]
                )));
            };
            let (mut t0, mut t1) = (b[0], b[2]);
            if let Some(w) = o.time_window {
                t0 = t0.max(w[0]);
                t1 = t1.min(w[1]);
            }
            if t0 <= t1 && t0 <= t_end {
                obstacles.push(Band { t0, t1, lo: b[1], hi: b[3] });
            }
        }
        let disc = model.discretise(h);
        let a2 = &model.a * &model.a;
        let ab = &model.a * &model.b;
        let mut evaluators = Vec::new();
        let mut limits = Vec::new();
        for (i, g) in generators.iter().enumerate() {
            g.validate().map_err(|e| gen_err(i, g, e.to_string()))?;
            if !g.certificate.is_certified() {
                return Err(gen_err(
                    i,
                    g,
                    "is not certified (its SOS check or its simulation check did not pass)".into(),
                ));
            }
            let sys = g.system().map_err(|e| gen_err(i, g, e.to_string()))?;
            if sys.name != system.name || sys.states != system.states || sys.reference.states != system.reference.states
            {
                return Err(gen_err(
                    i,
                    g,
                    format!("is for the system `{}`, generator 0 for `{}`", sys.name, system.name),
                ));
            }
            if g.time_varying || g.horizon.is_some() {
                return Err(gen_err(i, g, "is time-varying; trajectory optimisation pads by fixed funnels".into()));
            }
            if g.error != ErrorMapKind::Difference {
                return Err(gen_err(
                    i,
                    g,
                    "its error map is not `difference`; the funnel interval in a state needs e = x − x_r".into(),
                ));
            }
            let ev = g.evaluator().map_err(|e| gen_err(i, g, e.to_string()))?;
            let rb = ReferenceBox::of(g, &g.region);
            let (lo, hi) = rb.stacked();
            let mut l = Limits {
                state_lo: rb.state_lo,
                state_hi: rb.state_hi,
                input_lo: rb.input_lo,
                input_hi: rb.input_hi,
                between_samples: vec![0.0; n],
                chord: vec![f64::INFINITY; n],
                rate: 0.0,
                off_lo: 0.0,
                off_hi: 0.0,
            };
            for s in 0..n {
                let acc = abs_bound((0..n).map(|j| a2[(s, j)]).chain((0..m).map(|j| ab[(s, j)])), &lo, &hi);
                let restricted = l.state_lo[s].is_finite() || l.state_hi[s].is_finite();
                if restricted && !acc.is_finite() {
                    return Err(gen_err(
                        i,
                        g,
                        format!(
                            "the region does not bound d²{}/dt², which the between-samples margin of `{}` needs",
                            system.reference.states[s], system.reference.states[s]
                        ),
                    ));
                }
                l.between_samples[s] = if restricted { h * h / 8.0 * acc } else { 0.0 };
            }
            l.chord = model.chord_margins(&lo, &hi, h);
            l.rate =
                abs_bound((0..n).map(|j| model.a[(coord, j)]).chain((0..m).map(|j| model.b[(coord, j)])), &lo, &hi);
            if !l.rate.is_finite() {
                return Err(gen_err(
                    i,
                    g,
                    format!(
                        "the region does not bound d{}/dt, which the swept margin needs",
                        system.reference.states[coord]
                    ),
                ));
            }
            let centre: Vec<f64> = (0..n)
                .map(|s| {
                    if l.state_lo[s].is_finite() && l.state_hi[s].is_finite() {
                        0.5 * (l.state_lo[s] + l.state_hi[s])
                    } else {
                        0.0
                    }
                })
                .collect();
            // The padding is one interval for the whole region: for V̂ = eᵀP(x_r)e, the outer
            // funnel's, which holds the funnel at every reference state; for a quartic V̂, its
            // proved outer ellipse's.
            let shape = crate::section::geometry_evaluator(g).map_err(|e| gen_err(i, g, e.to_string()))?;
            let e = shape.project(0.0, &centre, &[coord]).map_err(|e| gen_err(i, g, e.to_string()))?;
            let w = e.shape[(0, 0)].max(0.0).sqrt();
            (l.off_lo, l.off_hi) = (e.center[0] - w, e.center[0] + w);
            evaluators.push(ev);
            limits.push(l);
        }
        // The sides an obstacle admits: some generator's region (tightened by its funnel) and
        // the workspace leave room there.
        let side_options = obstacles
            .iter()
            .map(|o| {
                let mut s = Vec::new();
                let room_above =
                    limits.iter().any(|l| l.state_hi[coord] + l.off_lo > o.hi) && scene.workspace[3] > o.hi;
                let room_below =
                    limits.iter().any(|l| l.state_lo[coord] + l.off_hi < o.lo) && scene.workspace[1] < o.lo;
                if room_above {
                    s.push(Side::Above);
                }
                if room_below {
                    s.push(Side::Below);
                }
                s
            })
            .collect();
        Ok(Self {
            start: scene.start.clone(),
            goal: [gb[1], gb[3]],
            scene,
            generators,
            evaluators,
            system,
            model,
            disc,
            h,
            n_steps,
            coord,
            obstacles,
            limits,
            side_options,
            constraint_margin: CONSTRAINT_MARGIN,
        })
    }

    /// Plan time of sample `k`.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.h
    }

    /// The generator of every step of a schedule.
    pub fn gen_of_step(&self, s: &Schedule) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.n_steps);
        for k in 0..self.n_steps {
            let j = s.switch_steps.iter().filter(|&&sw| sw <= k).count();
            out.push(s.sequence[j]);
        }
        out
    }

    /// The generators sample `k` touches: those of steps `k − 1` and `k`.
    pub(crate) fn gens_at(&self, gen_of_step: &[usize], k: usize) -> impl Iterator<Item = usize> {
        let before = k.checked_sub(1).map(|j| gen_of_step[j]);
        let after = gen_of_step.get(k).copied().filter(|g| Some(*g) != before);
        before.into_iter().chain(after)
    }

    /// The funnel interval offsets and the swept margin of sample `k`.
    pub(crate) fn padding(&self, gen_of_step: &[usize], k: usize) -> Pad {
        let mut p = Pad { lo: f64::INFINITY, hi: f64::NEG_INFINITY, delta: 0.0 };
        for g in self.gens_at(gen_of_step, k) {
            let l = &self.limits[g];
            p.lo = p.lo.min(l.off_lo);
            p.hi = p.hi.max(l.off_hi);
            p.delta = p.delta.max(0.5 * self.h * l.rate);
        }
        p
    }

    /// The funnel half-width `w` of generator `g` in the plane's state.
    pub fn half_width(&self, g: usize) -> f64 {
        0.5 * (self.limits[g].off_hi - self.limits[g].off_lo)
    }

    /// Solves one schedule: every admissible combination of obstacle sides (see the module
    /// doc), keeping the cheapest feasible.
    pub fn solve(&self, schedule: &Schedule, opts: &TrajoptOptions) -> TrajoptOutcome {
        let started = Instant::now();
        let mut out = TrajoptOutcome {
            status: TrajoptStatus::Infeasible,
            schedule: schedule.clone(),
            sides: vec![],
            solve_time: 0.0,
            qps: 0,
            cost: None,
            plan: None,
            joints: vec![],
            certified: false,
        };
        if let Err(why) = self.check_schedule(schedule, opts) {
            out.status = TrajoptStatus::Refused(why);
            return out;
        }
        let gos = self.gen_of_step(schedule);
        let windows = match dwell::dwell_windows(self, schedule, &gos) {
            Ok(w) => w,
            Err(why) => {
                out.status = TrajoptStatus::Refused(why);
                return out;
            }
        };
        let combos: usize = self.side_options.iter().map(|s| s.len()).product();
        let side_sets: Vec<Vec<Side>> = if combos == 0 {
            vec![] // an obstacle with no side: infeasible for every schedule
        } else if combos <= MAX_SIDE_COMBINATIONS {
            (0..combos)
                .map(|mut c| {
                    self.side_options
                        .iter()
                        .map(|s| {
                            let v = s[c % s.len()];
                            c /= s.len();
                            v
                        })
                        .collect()
                })
                .collect()
        } else {
            // The side the obstacle-free solution lies on.
            let free = qp::solve(&self.without_obstacles(), &gos, &[], &windows);
            out.qps += 1;
            out.solve_time += free.solve_time;
            if !matches!(free.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
                out.status = status_of(free.status);
                return out;
            }
            vec![self
                .obstacles
                .iter()
                .map(|o| {
                    let ks: Vec<usize> =
                        (0..=self.n_steps).filter(|&k| o.active_near(self.time(k), 0.5 * self.h)).collect();
                    let mean = ks.iter().map(|&k| free.z[k * self.model.n() + self.coord]).sum::<f64>()
                        / ks.len().max(1) as f64;
                    if mean >= 0.5 * (o.lo + o.hi) {
                        Side::Above
                    } else {
                        Side::Below
                    }
                })
                .collect()]
        };
        let mut best: Option<(qp::QpResult, Vec<Side>)> = None;
        let mut failure: Option<TrajoptStatus> = None;
        for sides in side_sets {
            let r = qp::solve(self, &gos, &sides, &windows);
            out.qps += 1;
            out.solve_time += r.solve_time;
            match r.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {
                    if best.as_ref().is_none_or(|(b, _)| r.cost < b.cost) {
                        best = Some((r, sides));
                    }
                }
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {}
                s => failure = Some(status_of(s)),
            }
        }
        let Some((r, sides)) = best else {
            out.status = failure.unwrap_or(TrajoptStatus::Infeasible);
            return out;
        };
        out.sides = sides.clone();
        // Re-propagate from x_0 with the inputs clamped into their bounds, and re-check.
        let (n, m) = (self.model.n(), self.model.m());
        let mut inputs = Vec::with_capacity(self.n_steps);
        let mut states = vec![self.start.clone()];
        for (k, &g) in gos.iter().enumerate() {
            let l = &self.limits[g];
            let u: Vec<f64> =
                (0..m).map(|j| r.z[n * (self.n_steps + 1) + k * m + j].clamp(l.input_lo[j], l.input_hi[j])).collect();
            let next = self.disc.step(&states[k], &u);
            states.push(next);
            inputs.push(u);
        }
        let violations = self.violations(&gos, &sides, &windows, &states, &inputs);
        if let Some(v) = violations.first() {
            out.status = TrajoptStatus::SolverFailed(format!(
                "Clarabel's solution ({:?}) fails the re-check: {v} ({} violations)",
                r.status,
                violations.len()
            ));
            return out;
        }
        out.cost = Some(self.h * inputs.iter().flatten().map(|u| u * u).sum::<f64>());
        let mut bounds = vec![0];
        bounds.extend(&schedule.switch_steps);
        bounds.push(self.n_steps);
        let stretches: Vec<switching::LevelStretch> = bounds
            .windows(2)
            .map(|w| {
                let g = gos[w[0]];
                switching::LevelStretch {
                    generator: &self.generators[g],
                    evaluator: &self.evaluators[g],
                    clock0: 0.0,
                    dt: self.h,
                    states: &states[w[0]..=w[1]],
                    inputs: &inputs[w[0]..w[1]],
                    between: &self.limits[g].chord,
                }
            })
            .collect();
        let levels = match switching::track_levels(&stretches, 0.0) {
            Ok(l) => l,
            Err(e) => {
                out.status = TrajoptStatus::SolverFailed(format!("the level rule could not be evaluated: {e}"));
                return out;
            }
        };
        out.joints = levels
            .joints
            .iter()
            .map(|j| {
                let s = bounds[j.stretch + 1];
                JointReport {
                    step: s,
                    time: self.time(s),
                    from: gos[s - 1],
                    to: gos[s],
                    inclusion_ratio: j.inclusion_ratio,
                    level_before: j.level_before,
                    level_after: j.level_after,
                    can_switch: j.passes,
                }
            })
            .collect();
        out.certified = out.joints.iter().all(|j| j.can_switch);
        out.plan = Some(self.plan(schedule, &gos, states, inputs, started.elapsed().as_secs_f64() * 1e3));
        out.status = TrajoptStatus::Solved;
        out
    }

    fn check_schedule(&self, s: &Schedule, opts: &TrajoptOptions) -> Result<(), String> {
        if s.sequence.is_empty() || s.sequence.len() != s.switch_steps.len() + 1 {
            return Err(format!(
                "a sequence of {} generators needs {} switch steps, got {}",
                s.sequence.len(),
                s.sequence.len().saturating_sub(1),
                s.switch_steps.len()
            ));
        }
        if let Some(g) = s.sequence.iter().find(|&&g| g >= self.generators.len()) {
            return Err(format!("generator {g} does not exist; the problem has {}", self.generators.len()));
        }
        if s.sequence.windows(2).any(|w| w[0] == w[1]) {
            return Err(format!("sequence {:?} repeats a generator at a joint", s.sequence));
        }
        opts.switch_rule.admits(&s.switch_steps, self.n_steps)?;
        let g0 = s.sequence[0];
        let inside = self.evaluators[g0].contains_state(&self.system, 0.0, &self.start, &self.start).unwrap_or(false);
        if !inside {
            return Err(format!("the start {:?} is not inside generator {g0}'s funnel around itself", self.start));
        }
        Ok(())
    }

    fn without_obstacles(&self) -> TrajoptProblem {
        TrajoptProblem {
            scene: self.scene.clone(),
            generators: self.generators.clone(),
            evaluators: self.evaluators.clone(),
            system: self.system.clone(),
            model: self.model.clone(),
            disc: self.disc.clone(),
            obstacles: vec![],
            limits: self.limits.clone(),
            side_options: vec![],
            start: self.start.clone(),
            goal: self.goal,
            ..*self
        }
    }

    /// Every constraint of the QP that the states and inputs break, re-checked with no
    /// tolerance (the QP asked for [`CONSTRAINT_MARGIN`] inside each): dynamics to `1e-9`,
    /// regions with the between-samples margin, the workspace, the obstacles on their sides,
    /// the goal. Empty: the reference is admissible and its funnels clear the scene.
    pub(crate) fn violations(
        &self,
        gos: &[usize],
        sides: &[Side],
        windows: &[dwell::DwellBox],
        states: &[Vec<f64>],
        inputs: &[Vec<f64>],
    ) -> Vec<String> {
        let mut v = Vec::new();
        let c = self.coord;
        if states.len() != self.n_steps + 1 || inputs.len() != self.n_steps {
            return vec![format!("{} states and {} inputs for {} steps", states.len(), inputs.len(), self.n_steps)];
        }
        if states[0] != self.start {
            v.push(format!("x_0 = {:?} is not the start {:?}", states[0], self.start));
        }
        for k in 0..self.n_steps {
            let next = self.disc.step(&states[k], &inputs[k]);
            if next.iter().zip(&states[k + 1]).any(|(a, b)| (a - b).abs() > 1e-9 * (1.0 + a.abs())) {
                v.push(format!("step {k}: x_{{k+1}} = {:?}, the dynamics give {next:?}", states[k + 1]));
            }
            let l = &self.limits[gos[k]];
            for (j, u) in inputs[k].iter().enumerate() {
                if !(l.input_lo[j] <= *u && *u <= l.input_hi[j]) {
                    v.push(format!("step {k}: input {j} = {u} outside [{}, {}]", l.input_lo[j], l.input_hi[j]));
                }
            }
        }
        for (k, x) in states.iter().enumerate() {
            for g in self.gens_at(gos, k) {
                let l = &self.limits[g];
                for (i, xi) in x.iter().enumerate() {
                    let mg = l.between_samples[i];
                    if !(l.state_lo[i] + mg <= *xi && *xi <= l.state_hi[i] - mg) {
                        v.push(format!("sample {k}: state {i} = {xi} outside generator {g}'s region less {mg}"));
                    }
                }
            }
            let p = self.padding(gos, k);
            let (lo, hi) = (x[c] + p.lo - p.delta, x[c] + p.hi + p.delta);
            let ws = self.scene.workspace;
            if !(ws[1] <= lo && hi <= ws[3]) {
                v.push(format!("sample {k}: funnel [{lo}, {hi}] leaves the workspace"));
            }
            for (j, (o, side)) in self.obstacles.iter().zip(sides).enumerate() {
                let clear = match side {
                    Side::Above => lo >= o.hi,
                    Side::Below => hi <= o.lo,
                };
                if o.active_near(self.time(k), 0.5 * self.h) && !clear {
                    v.push(format!("sample {k}: funnel [{lo}, {hi}] meets obstacle {j} [{}, {}]", o.lo, o.hi));
                }
            }
        }
        for d in windows {
            let chord = &self.limits[d.generator].chord;
            for (k, x) in states.iter().enumerate().take(d.k1 + 1).skip(d.k0) {
                for (i, xi) in x.iter().enumerate() {
                    let bounded = d.state_lo[i].is_finite() || d.state_hi[i].is_finite();
                    if bounded && !(d.state_lo[i] + chord[i] <= *xi && *xi <= d.state_hi[i] - chord[i]) {
                        v.push(format!("sample {k}: state {i} = {xi} outside the dwell box less {}", chord[i]));
                    }
                }
            }
            for (k, uk) in inputs.iter().enumerate().take(d.k1).skip(d.k0) {
                for (j, u) in uk.iter().enumerate() {
                    if !(d.input_lo[j] <= *u && *u <= d.input_hi[j]) {
                        v.push(format!("step {k}: input {j} = {u} outside the dwell box"));
                    }
                }
            }
        }
        let p = self.padding(gos, self.n_steps);
        let xn = states[self.n_steps][c];
        if !(self.goal[0] <= xn + p.lo && xn + p.hi <= self.goal[1]) {
            v.push(format!("the final funnel [{}, {}] is not inside the goal {:?}", xn + p.lo, xn + p.hi, self.goal));
        }
        v
    }

    fn plan(&self, s: &Schedule, gos: &[usize], states: Vec<Vec<f64>>, inputs: Vec<Vec<f64>>, ms: f64) -> Plan {
        // Embed the generators used, in order of first use.
        let mut used: Vec<usize> = Vec::new();
        for &g in &s.sequence {
            if !used.contains(&g) {
                used.push(g);
            }
        }
        let mut bounds = vec![0];
        bounds.extend(&s.switch_steps);
        bounds.push(self.n_steps);
        let segments = bounds
            .windows(2)
            .map(|w| Segment {
                generator: used.iter().position(|&g| g == gos[w[0]]).expect("used"),
                t0: self.time(w[0]),
                clock0: 0.0,
                dt: self.h,
                states: states[w[0]..=w[1]].to_vec(),
                inputs: inputs[w[0]..w[1]].to_vec(),
            })
            .collect();
        Plan {
            format: PLAN_FORMAT.into(),
            system: self.system.name.clone(),
            scene: self.scene.clone(),
            generators: used.iter().map(|&g| self.generators[g].clone()).collect(),
            start: self.start.clone(),
            segments,
            duration: self.time(self.n_steps),
            stats: PlanStats { planning_ms: ms, planner: "trajopt".into(), ..PlanStats::default() },
        }
    }
}

fn status_of(s: SolverStatus) -> TrajoptStatus {
    match s {
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => TrajoptStatus::Infeasible,
        other => TrajoptStatus::SolverFailed(format!("Clarabel stopped with {other:?}")),
    }
}
