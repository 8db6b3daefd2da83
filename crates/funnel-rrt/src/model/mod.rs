//! Reference models: the planners' view of a system (after OMPL's `StatePropagator` and
//! `ControlSampler`).
//!
//! A planner needs more than the reference dynamics `ẋ_r = f_r(x_r, u_r)`: it propagates a
//! reference state under a held input, samples admissible inputs from a generator's region,
//! bounds how far the reference position and the funnel move over a step, projects a reference
//! state into the workspace, and, where the model allows it, steers exactly between two
//! states. [`ReferenceModel`] is that interface; every planner is written against it and none
//! names a robot. Each kind of model is one file:
//!
//! * [`car`] — the kinematic car `ṗ = v t(θ)`, `θ̇ = v u/l`, `v̇ = a` in any heading convention
//!   and state order: exact propagation, closed-form curvature-bounded (Dubins) steering;
//! * [`linear`] — linear time-invariant models `ẋ = Ax + Bu` (the point robot, the pendulum's
//!   double integrator): exact discretisation, exact minimum-energy steering between states;
//! * [`general`] — every other reference model, built from the spec's dynamics: an RK4
//!   integrator, motion bounds from an interval enclosure of the dynamics over the region, and
//!   steering by sampled held inputs (no exact steering).
//!
//! [`for_generators`] picks the first kind that recognises the system, from what its reference
//! dynamics compute (never from names).

pub mod car;
pub mod general;
mod height;
pub mod linear;
mod region_index;

pub use car::{CarLimits, CarModel, CarReference};
pub use general::GeneralModel;
pub(crate) use height::height_state;
pub use linear::{Discretisation, LinearModel, LinearReference};
pub(crate) use region_index::RegionIndex;

use funnel_core::{FunnelGenerator, System};
use rand_chacha::ChaCha8Rng;

/// A stretch of constant reference inputs: `steps` steps of `dt` under `input`.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// The held reference input.
    pub input: Vec<f64>,
    /// The step.
    pub dt: f64,
    /// The number of steps.
    pub steps: usize,
}

impl Phase {
    /// Duration `steps · dt`.
    pub fn duration(&self) -> f64 {
        self.dt * self.steps as f64
    }
}

/// Bounds on the reference's motion over a step: how fast its position moves in the plane,
/// `|ṗ_r| ≤ speed`, how fast its height changes, `|ż_r| ≤ climb` (0 for a model without a
/// height state), and how fast its heading turns, `|θ̇_r| ≤ turn` (0 without a heading). In
/// space the position moves at most `hypot(speed, climb)` ([`Motion::speed3`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Bound on the position's speed in the plane.
    pub speed: f64,
    /// Bound on the heading's rate.
    pub turn: f64,
    /// Bound on the height's rate (0 without a height).
    pub climb: f64,
}

impl Motion {
    /// The bound on the position's speed in space, `hypot(speed, climb)`.
    pub fn speed3(&self) -> f64 {
        self.speed.hypot(self.climb)
    }
}

/// Where a planner wants an edge to go: a workspace position and, where it matters, a
/// direction of travel there (a unit vector, or zero for "any").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The position, in the scene's plane.
    pub position: [f64; 2],
    /// The direction of travel wanted there (unit), or `[0, 0]`.
    pub direction: [f64; 2],
    /// The height wanted there, in a 3D scene (the third position state,
    /// [`ReferenceModel::height`]); `None` in a plane, where the height is the model's to keep.
    pub height: Option<f64>,
}

/// Limits of one steering call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteerOptions {
    /// Longest edge, metres of reference path.
    pub max_len: f64,
    /// Largest step, seconds.
    pub max_dt: f64,
    /// The speed the reference should travel at, where the model has a speed (clamped into the
    /// region); `None`: the region's top speed.
    pub cruise_speed: Option<f64>,
}

/// An exact connection between two poses (a waypoint leg): its held-input phases and a label of
/// the path (e.g. a Dubins word `R0.70 S0.11 R0.70`).
#[derive(Clone, Debug, PartialEq)]
pub struct PoseConnection {
    /// The phases, from the first pose.
    pub phases: Vec<Phase>,
    /// What the path is, for reports.
    pub label: String,
}

/// The reference model of a system, with the limits each generator's region gives it.
///
/// Generators are referred to by their index in the list the model was built for
/// ([`for_generators`]). States and inputs are in the system's reference order.
pub trait ReferenceModel: std::fmt::Debug + Send + Sync {
    /// What kind of model this is, for messages (`"kinematic car"`, `"linear"`, `"general"`).
    fn kind(&self) -> &'static str;

    /// The position states of the scene's plane.
    fn plane(&self) -> [usize; 2];

    /// The workspace position of a reference state.
    #[inline]
    fn position(&self, x: &[f64]) -> [f64; 2] {
        let [i, j] = self.plane();
        [x[i], x[j]]
    }

    /// The heading state, for a model that has one (its difference is wrapped in comparisons).
    fn heading(&self) -> Option<usize>;

    /// The height state — the third position state of the system's frame — for a model that
    /// plans in 3D scenes; `None` for one that lives in a plane.
    fn height(&self) -> Option<usize> {
        None
    }

    /// The position of a reference state in space: the plane's two coordinates and the height
    /// (0 without a height state).
    #[inline]
    fn position3(&self, x: &[f64]) -> [f64; 3] {
        let [i, j] = self.plane();
        [x[i], x[j], self.height().map_or(0.0, |k| x[k])]
    }

    /// The unit direction of travel at a reference state (zero where the model does not know
    /// it, e.g. at rest): the planners' nearest-neighbour metric uses it.
    fn direction(&self, x: &[f64]) -> [f64; 2];

    /// The direction of travel at the angle `a` of the model's own angle convention (its
    /// heading's, for a vehicle; counter-clockwise from +x otherwise): how the planners turn a
    /// sampled angle into a [`Target`] direction.
    fn direction_at(&self, a: f64) -> [f64; 2] {
        [a.cos(), a.sin()]
    }

    /// The angle of a direction of travel in the model's own convention (the inverse of
    /// [`Self::direction_at`]).
    fn angle_of(&self, d: [f64; 2]) -> f64 {
        d[1].atan2(d[0])
    }

    /// `x ← ` the solution from `x` under the input `u` held over `h` (exact where the model
    /// allows, else to integrator accuracy far below the plan checker's tolerance).
    fn propagate(&self, x: &mut [f64], u: &[f64], h: f64);

    /// The largest motion of the reference anywhere in generator `g`'s region (one bound per
    /// generator, for the planner's swept margin).
    fn top_motion(&self, g: usize) -> Motion;

    /// A bound on the motion over a held-input step of `h` from `x` (at most
    /// [`Self::top_motion`]; tighter where the model knows better).
    fn motion_bound(&self, g: usize, _x: &[f64], _u: &[f64], _h: f64) -> Motion {
        self.top_motion(g)
    }

    /// How far each reference state can leave the chord between two samples `h` apart under a
    /// held input in `g`'s region: `M_i h²/8`, `M_i ≥ |ẍ_{r,i}|` (`∞` where unknown).
    fn chord_margins(&self, g: usize, h: f64) -> Vec<f64>;

    /// A reference input drawn from generator `g`'s region (the control sampler): uniform in
    /// the box of its reference inputs, written into `out`.
    fn sample_input(&self, g: usize, rng: &mut ChaCha8Rng, out: &mut [f64]);

    /// Phases of held inputs in `g`'s region that drive the reference from `from` towards
    /// `target`, cut at `opts.max_len` of path, with steps of at most `opts.max_dt`; `None` if
    /// the model finds none. Randomness (a control sampler) comes from `rng`.
    fn steer(
        &self,
        g: usize,
        from: &[f64],
        target: &Target,
        opts: &SteerOptions,
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Phase>>;

    /// Phases that drive the reference from `from` to the state `to` exactly (within rounding),
    /// in `g`'s region, faster than `within` seconds; `None` when the model cannot steer
    /// exactly or finds no such connection. The shortcutter uses it.
    fn connect(&self, _g: usize, _from: &[f64], _to: &[f64], _max_dt: f64, _within: f64) -> Option<Vec<Phase>> {
        None
    }

    /// Exact connections between two poses `[x, y, heading]` at speeds `speeds` (start, end),
    /// with turns of the given widths (multiples of the sharpest), steps of at most `max_dt`,
    /// shortest first — the alternatives waypoint chaining tries. Empty when the model has no
    /// exact pose-to-pose steering.
    fn pose_connections(
        &self,
        _g: usize,
        _from: [f64; 3],
        _to: [f64; 3],
        _speeds: [f64; 2],
        _widths: &[f64],
        _max_dt: f64,
    ) -> Vec<PoseConnection> {
        Vec::new()
    }

    /// The reference state at a pose `[x, y, heading]` with speed `speed` (waypoint chaining's
    /// states); `None` for a model without poses.
    fn pose_state(&self, _pose: [f64; 3], _speed: f64) -> Option<Vec<f64>> {
        None
    }

    /// The pose `[x, y, heading]` and speed of a reference state, for a model with poses.
    fn pose_of(&self, _x: &[f64]) -> Option<([f64; 3], f64)> {
        None
    }

    /// The linear model `ẋ = Ax + Bu` behind this reference model, if it is one (trajectory
    /// optimisation needs it).
    fn linear(&self) -> Option<&LinearModel> {
        None
    }

    /// Why the planner cannot steer in generator `g`'s region, if it cannot (a car whose region
    /// does not let it turn both ways, say).
    fn steering_refusal(&self, _g: usize) -> Option<String> {
        None
    }

    /// The largest absolute difference between two reference states, headings compared modulo
    /// a full turn.
    fn state_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        let h = self.heading();
        a.iter().zip(b).enumerate().fold(0.0f64, |m, (i, (p, q))| {
            let d = if Some(i) == h { funnel_core::system::wrap_angle(p - q) } else { p - q };
            m.max(d.abs())
        })
    }
}

/// Why a system's reference cannot be planned with.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The system has no workspace position to plan in.
    #[error("the system `{system}` has no position to plan in: {why}")]
    NoPosition {
        /// The system's name.
        system: String,
        /// What the frame recognition found.
        why: String,
    },
    /// A generator's region does not bound what the planner needs (a speed, a turn rate, an
    /// input), or does not let the reference move.
    #[error("generator {index} (`{name}`): {message}")]
    Region {
        /// Its position in the list given.
        index: usize,
        /// Its name.
        name: String,
        /// What is missing.
        message: String,
    },
}

/// The reference model of `system` with the limits of each of `generators` (all for that
/// system): the kinematic car where the reference is one, else a linear model where it is one,
/// else the general model. Fails, naming why, when the system has no position to plan in or a
/// region does not bound the motion.
pub fn for_generators(system: &System, generators: &[FunnelGenerator]) -> Result<Box<dyn ReferenceModel>, ModelError> {
    if let Some(car) = CarModel::detect(system) {
        return Ok(Box::new(car::CarReference::new(car, system, generators)?));
    }
    if let Ok(lin) = LinearModel::detect(system) {
        if let Some(r) = LinearReference::new(lin, system, generators)? {
            return Ok(Box::new(r));
        }
    }
    Ok(Box::new(GeneralModel::new(system, generators)?))
}

/// A uniform draw from the box `[lo, hi]` (a point where it is one), into `out`.
pub(crate) fn uniform_in(lo: &[f64], hi: &[f64], rng: &mut ChaCha8Rng, out: &mut [f64]) {
    use rand::Rng;
    for ((o, &a), &b) in out.iter_mut().zip(lo).zip(hi) {
        // `a + t (b − a)` as a convex combination: `b − a` overflows for bounds near ±f64::MAX.
        *o = if a < b {
            let t: f64 = rng.gen();
            (a * (1.0 - t) + b * t).clamp(a, b)
        } else {
            a
        };
    }
}
