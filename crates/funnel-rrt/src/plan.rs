//! The plan file, `funnelgen.plan/1`: a self-contained, re-checkable plan.
//!
//! ```json
//! {"format": "funnelgen.plan/1",
//!  "system": "bicycle",
//!  "scene": {"workspace": [-5, -8, 5, 8], "...": "the scene as read"},
//!  "generators": [{"format": "funnelgen.generator/1", "...": "each generator used, whole"}],
//!  "start": [0, -6, 0, 1],
//!  "segments": [
//!    {"generator": 0, "t0": 0.0, "clock0": 0.0, "dt": 0.05,
//!     "states": [[0, -6, 0, 1], [0.0, -5.95, 0.0, 1.0]],
//!     "inputs": [[0.0, 0.0]]}],
//!  "duration": 14.2,
//!  "stats": {"seed": 1, "planning_ms": 2.1, "nodes": 180, "collision_checks": 5400}}
//! ```
//!
//! * `segments` are in time order; `generator` indexes `generators`; `t0` is plan time at the
//!   segment's start and `clock0` the generator's own clock there (0 for a time-invariant
//!   generator; a time-varying one needs `clock0 + n·dt ≤ horizon`); `dt` is the step.
//! * `states` holds `n + 1` reference states (in the generator's reference-state order) and
//!   `inputs` the `n` reference inputs, each held over its step: `states[k+1]` is the reference
//!   model's solution from `states[k]` under `inputs[k]` over `dt`.
//! * Consecutive segments join: the first state of one is the last of the one before and its
//!   `t0` the previous end time; where the generator changes, the switching test holds.
//! * Every state and input lies in its generator's region; the funnel's position cross-section
//!   stays in the workspace and off every obstacle active at the time, at every sample and in
//!   between; the final cross-section lies in the goal; the true start state is in the first
//!   funnel. [`crate::check`] re-checks all of it from the file alone.
//!
//! Fields may be added; none of the above changes meaning within `/1`. Writing is
//! deterministic: the same plan gives the same bytes, so plans from the same inputs and seed
//! differ only in their timing field (`stats.planning_ms`).

use crate::scene::{Scene, SceneError, SpatialScene};
use funnel_core::{FunnelGenerator, System};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

/// The format tag of plan files this version reads and writes.
pub const PLAN_FORMAT: &str = "funnelgen.plan/1";

/// Why a plan cannot be read, written, checked or drawn: one variant per cause, with the part
/// of the plan it names.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The file could not be read or written.
    #[error("invalid plan: {}: {message}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The file at `path` holds no valid plan; `error` says why.
    #[error("invalid plan: {}: {}", .path.display(), .error.reason())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with its text.
        error: Box<PlanError>,
    },
    /// Not JSON, or JSON that is not a plan (a missing, unknown or mistyped field).
    #[error("invalid plan: {0}")]
    Parse(String),
    /// The `format` field is absent (`found: None`) or names another format.
    #[error("invalid plan: {}", match .found { Some(f) => format!("file has format `{f}`, this version reads `{PLAN_FORMAT}`"), None => format!("no `format` field; expected `{PLAN_FORMAT}`") })]
    Format {
        /// The format the file names.
        found: Option<String>,
    },
    /// The plan's parts do not fit together (lengths, steps, times, joints, horizons);
    /// `segment` is the first segment at fault, if one is.
    #[error("invalid plan: {problem}")]
    Inconsistent {
        /// The segment at fault.
        segment: Option<usize>,
        /// What does not fit, naming the segment, state or input.
        problem: String,
    },
    /// The plan's scene is not valid.
    #[error("invalid plan: {0}")]
    Scene(#[from] SceneError),
    /// The plan embeds no generator.
    #[error("invalid plan: the plan embeds no generator")]
    NoGenerator,
    /// A generator the plan embeds is not valid, or its system cannot be built.
    #[error("invalid plan: generator {index}: {problem}")]
    Generator {
        /// The generator's index in the plan.
        index: usize,
        /// What is wrong with it.
        problem: String,
    },
    /// The generators are not all for the same system.
    #[error("invalid plan: generator {index} is for the system `{system}`, generator 0 for `{first}`")]
    MixedSystems {
        /// The first generator whose system differs from generator 0's.
        index: usize,
        /// Its system.
        system: String,
        /// Generator 0's system.
        first: String,
    },
    /// A field of the plan claims what its generators contradict (the plan names another
    /// system than the generators it embeds).
    #[error("invalid plan: `{field}` is `{claims}`, but {found}")]
    Metadata {
        /// The plan's field.
        field: &'static str,
        /// What the field says.
        claims: String,
        /// What the generators say instead.
        found: String,
    },
    /// Evaluating the plan's funnels or integrating its system failed (a value outside what
    /// the generator's polynomials accept, a reference that cannot be replayed).
    #[error("invalid plan: {0}")]
    Evaluation(String),
    /// A valid plan this checker or picture does not read (e.g. a scene in state coordinates
    /// with other obstacles than boxes).
    #[error("unsupported plan: {0}")]
    Unsupported(String),
    /// A check option out of its range.
    #[error("invalid check options: {0}")]
    Options(String),
    /// The check's closed-loop runs would take more steps than its limits.
    #[error("check too large: {0}")]
    TooMuchWork(String),
    /// The check was cancelled (Ctrl-C).
    #[error("the check was interrupted")]
    Interrupted,
    /// A simulation worker of the check panicked (a bug: please report it).
    #[error("a simulation worker panicked")]
    WorkerPanicked,
}

impl PlanError {
    /// The message without the `invalid plan: ` its display starts with, to be set in a
    /// context that says which plan.
    pub(crate) fn reason(&self) -> String {
        let text = self.to_string();
        text.strip_prefix("invalid plan: ").map(str::to_string).unwrap_or(text)
    }
}

/// One stretch of the plan under one generator, sampled at a fixed step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Index into [`Plan::generators`].
    pub generator: usize,
    /// Plan time at the segment's start, seconds.
    pub t0: f64,
    /// The generator's own clock at the segment's start (0 for a time-invariant generator).
    pub clock0: f64,
    /// The step, seconds.
    pub dt: f64,
    /// `n + 1` reference states.
    pub states: Vec<Vec<f64>>,
    /// `n` reference inputs, each held over its step.
    pub inputs: Vec<Vec<f64>>,
}

impl Segment {
    /// Number of steps `n`.
    pub fn steps(&self) -> usize {
        self.inputs.len()
    }

    /// Plan time at the segment's end.
    pub fn t_end(&self) -> f64 {
        self.t0 + self.dt * self.steps() as f64
    }
}

/// How the plan was found.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanStats {
    /// The planner's seed.
    pub seed: u64,
    /// Wall-clock planning time in milliseconds (the only field that varies between runs).
    pub planning_ms: f64,
    /// Nodes of the funnel tree.
    pub nodes: usize,
    /// Funnel-versus-obstacle narrow-phase tests.
    pub collision_checks: u64,
    /// RRT iterations (samples drawn).
    pub iterations: usize,
    /// The plan's duration before shortcutting, seconds.
    pub duration_before_shortcut: f64,
    /// The planner that made the plan (`rrt`).
    pub planner: String,
}

/// A scene a plan file can hold: the plane's [`Scene`] or a [`SpatialScene`]. The file is the
/// same in both dimensions; only the scene (its workspace's length) says which.
pub trait PlanScene: Clone + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned {
    /// The workspace's dimension: 2 or 3.
    const DIMENSION: usize;
    /// Validates the scene (shapes, time windows, start, goal).
    fn validate(&self) -> Result<(), SceneError>;
    /// The true start state.
    fn start(&self) -> &[f64];
}

impl PlanScene for Scene {
    const DIMENSION: usize = 2;
    fn validate(&self) -> Result<(), SceneError> {
        Scene::validate(self)
    }
    fn start(&self) -> &[f64] {
        &self.start
    }
}

impl PlanScene for SpatialScene {
    const DIMENSION: usize = 3;
    fn validate(&self) -> Result<(), SceneError> {
        SpatialScene::validate(self)
    }
    fn start(&self) -> &[f64] {
        &self.start
    }
}

/// A plan: the scene, the generators, and the reference in segments. `Plan` is a plan in the
/// plane; `Plan<SpatialScene>` ([`SpatialPlan`]) one in space; [`AnyPlan`] reads either.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "S: PlanScene")]
pub struct Plan<S = Scene> {
    /// Always [`PLAN_FORMAT`].
    pub format: String,
    /// The system's name.
    pub system: String,
    /// The scene, as read.
    pub scene: S,
    /// Every generator used, whole.
    pub generators: Vec<FunnelGenerator>,
    /// The true start state.
    pub start: Vec<f64>,
    /// The reference, in time order.
    pub segments: Vec<Segment>,
    /// Plan duration, seconds.
    pub duration: f64,
    /// How it was found.
    pub stats: PlanStats,
}

/// A plan in space: its scene is a [`SpatialScene`].
pub type SpatialPlan = Plan<SpatialScene>;

/// Reads a plan file with `read`, naming the file in any error.
fn load_with<T>(path: &std::path::Path, read: fn(&str) -> Result<T, PlanError>) -> Result<T, PlanError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| PlanError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    read(&text).map_err(|e| PlanError::InFile { path: path.to_path_buf(), error: Box::new(e) })
}

/// The plan file's JSON with its format tag checked, and the dimension of its scene (the
/// length of the scene's workspace over two; `None` when there is no such array).
fn plan_value(text: &str) -> Result<(serde_json::Value, Option<usize>), PlanError> {
    funnel_core::json::check_unique_keys(text).map_err(|e| PlanError::Parse(format!("not valid JSON: {e}")))?;
    let raw: serde_json::Value =
        serde_json::from_str(text).map_err(|e| PlanError::Parse(format!("not valid JSON: {e}")))?;
    match raw.get("format").and_then(|f| f.as_str()) {
        Some(PLAN_FORMAT) => {}
        Some(other) => return Err(PlanError::Format { found: Some(other.to_string()) }),
        None => return Err(PlanError::Format { found: None }),
    }
    let n = raw.get("scene").and_then(|s| s.get("workspace")).and_then(|w| w.as_array()).map(Vec::len);
    Ok((raw, n))
}

impl<S: PlanScene> Plan<S> {
    fn from_value(raw: serde_json::Value, workspace_len: Option<usize>) -> Result<Self, PlanError> {
        if let Some(n) = workspace_len.filter(|&n| n != 2 * S::DIMENSION) {
            return Err(PlanError::Unsupported(format!(
                "the plan's scene has a workspace of {n} numbers; this reader takes plans in {}D (a workspace of {})",
                S::DIMENSION,
                2 * S::DIMENSION
            )));
        }
        let p: Self = serde_json::from_value(raw).map_err(|e| PlanError::Parse(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// The plan as pretty-printed JSON (deterministic).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a plan serialises")
    }

    /// Writes the plan file atomically (an existing file survives any failure).
    pub fn save(&self, path: &std::path::Path) -> Result<(), PlanError> {
        funnel_core::atomic::write_atomic(path, self.to_json().as_bytes())
            .map_err(|e| PlanError::Io { path: path.to_path_buf(), message: e.to_string() })
    }

    /// Structural consistency: format, generator indices, state and input lengths, finite
    /// numbers, positive steps, segments that join in time and state.
    pub fn validate(&self) -> Result<(), PlanError> {
        let whole = |problem: String| Err(PlanError::Inconsistent { segment: None, problem });
        if self.format != PLAN_FORMAT {
            return Err(PlanError::Format { found: Some(self.format.clone()) });
        }
        self.scene.validate()?;
        if self.generators.is_empty() {
            return Err(PlanError::NoGenerator);
        }
        for (i, g) in self.generators.iter().enumerate() {
            g.validate()
                .and_then(|()| g.check_seal())
                .map_err(|e| PlanError::Generator { index: i, problem: e.to_string() })?;
            if g.system.name != self.system {
                return Err(PlanError::Metadata {
                    field: "system",
                    claims: self.system.clone(),
                    found: format!("generator {i} is for the system `{}`", g.system.name),
                });
            }
        }
        if self.segments.is_empty() {
            return whole("the plan has no segment".into());
        }
        if self.start.iter().any(|x| !x.is_finite()) {
            return whole(format!("start {:?} is not finite", self.start));
        }
        let mut t = 0.0;
        let mut last: Option<&Vec<f64>> = None;
        for (k, s) in self.segments.iter().enumerate() {
            let bad = |problem: String| Err(PlanError::Inconsistent { segment: Some(k), problem });
            let Some(g) = self.generators.get(s.generator) else {
                return bad(format!(
                    "segment {k} names generator {}, the plan has {}",
                    s.generator,
                    self.generators.len()
                ));
            };
            let (n, m) = (g.ref_state_vars.len(), g.ref_input_vars.len());
            if !(s.dt > 0.0 && s.dt.is_finite()) {
                return bad(format!("segment {k}: step dt = {} must be positive and finite", s.dt));
            }
            if !(s.t0.is_finite() && s.clock0.is_finite() && s.clock0 >= 0.0) {
                return bad(format!("segment {k}: t0 = {} and clock0 = {} must be finite, clock0 ≥ 0", s.t0, s.clock0));
            }
            if s.inputs.is_empty() || s.states.len() != s.inputs.len() + 1 {
                return bad(format!(
                    "segment {k} has {} states and {} inputs; it needs n ≥ 1 inputs and n + 1 states",
                    s.states.len(),
                    s.inputs.len()
                ));
            }
            if let Some((j, x)) =
                s.states.iter().enumerate().find(|(_, x)| x.len() != n || x.iter().any(|v| !v.is_finite()))
            {
                return bad(format!("segment {k}, state {j}: {x:?} is not {n} finite numbers"));
            }
            if let Some((j, u)) =
                s.inputs.iter().enumerate().find(|(_, u)| u.len() != m || u.iter().any(|v| !v.is_finite()))
            {
                return bad(format!("segment {k}, input {j}: {u:?} is not {m} finite numbers"));
            }
            if (s.t0 - t).abs() > 1e-9 * (1.0 + t.abs()) {
                return bad(format!("segment {k} starts at t0 = {}, the previous one ends at {t}", s.t0));
            }
            if let Some(prev) = last {
                if prev.len() != s.states[0].len() || prev.iter().zip(&s.states[0]).any(|(a, b)| (a - b).abs() > 1e-9) {
                    return bad(format!("segment {k} starts at {:?}, the previous one ends at {prev:?}", s.states[0]));
                }
            }
            if let Some(h) = g.horizon {
                let end = s.clock0 + s.dt * s.steps() as f64;
                if end > h * (1.0 + 1e-12) {
                    return bad(format!(
                        "segment {k} runs generator {} to clock {end}, past its horizon {h}",
                        s.generator
                    ));
                }
            }
            t = s.t_end();
            // An infinite end time would pass the joint tests below (∞ > ∞ is false).
            if !t.is_finite() {
                return bad(format!("segment {k} ends at t = {t}: dt = {} over {} steps is too long", s.dt, s.steps()));
            }
            last = s.states.last();
        }
        if (self.duration - t).abs() > 1e-9 * (1.0 + t.abs()) {
            return whole(format!("duration {} differs from the end of the last segment, {t}", self.duration));
        }
        Ok(())
    }

    /// The system of the plan's generators, all checked to be for the same system.
    pub fn system(&self) -> Result<System, PlanError> {
        let g0 = self.generators.first().ok_or(PlanError::NoGenerator)?;
        let system = g0.system().map_err(|e| PlanError::Generator { index: 0, problem: e.to_string() })?;
        for (i, g) in self.generators.iter().enumerate() {
            let s = g.system().map_err(|e| PlanError::Generator { index: i, problem: e.to_string() })?;
            if s.name != system.name || s.states != system.states || s.reference.states != system.reference.states {
                return Err(PlanError::MixedSystems { index: i, system: s.name, first: system.name });
            }
        }
        Ok(system)
    }

    /// The reference states that are the workspace position `(x, y)`: the plane of its system's
    /// frame (the first two states for a system without one).
    pub fn position_states(&self) -> Result<[usize; 2], PlanError> {
        Ok(self.system()?.position_plane())
    }

    /// Every reference sample `(plan time, segment, index in the segment)` in time order, a joint
    /// between two segments once (as the first sample of the later one).
    pub fn samples(&self) -> impl Iterator<Item = (f64, usize, usize)> + '_ {
        let last = self.segments.len() - 1;
        self.segments.iter().enumerate().flat_map(move |(k, s)| {
            let n = if k == last { s.states.len() } else { s.states.len() - 1 };
            (0..n).map(move |j| (s.t0 + s.dt * j as f64, k, j))
        })
    }
}

// Reading is in the plane only: `Plan::load` names `Plan<_>` in an expression, so a second impl
// would make every caller spell the dimension; a plan in space is read with `AnyPlan`.
impl Plan {
    /// Reads a plan in the plane from JSON: the format tag first, then the fields, then the
    /// structure (indices, lengths, joints, finite numbers). Whether the plan is *safe* is
    /// [`crate::check::check_plan`]'s question. A plan in space is refused naming it
    /// ([`AnyPlan::from_json`] reads both).
    pub fn from_json(text: &str) -> Result<Self, PlanError> {
        let (raw, n) = plan_value(text)?;
        Self::from_value(raw, n)
    }

    /// Reads a plan file in the plane.
    pub fn load(path: &std::path::Path) -> Result<Self, PlanError> {
        load_with(path, Self::from_json)
    }
}

/// A plan file of either dimension, as its scene's workspace says.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyPlan {
    /// A plan in the plane.
    Planar(Plan),
    /// A plan in space.
    Spatial(SpatialPlan),
}

impl AnyPlan {
    /// Reads a plan of either dimension (a scene workspace of 4 numbers: the plane; 6: space).
    pub fn from_json(text: &str) -> Result<Self, PlanError> {
        let (raw, n) = plan_value(text)?;
        match n {
            Some(6) => SpatialPlan::from_value(raw, n).map(AnyPlan::Spatial),
            Some(4) | None => Plan::from_value(raw, n).map(AnyPlan::Planar),
            Some(n) => {
                Err(PlanError::Parse(format!("the scene's workspace has {n} numbers: give 4 (a plane) or 6 (3D)")))
            }
        }
    }

    /// Reads a plan file of either dimension.
    pub fn load(path: &std::path::Path) -> Result<Self, PlanError> {
        load_with(path, Self::from_json)
    }

    /// The plan in space, if it is one.
    pub fn spatial(&self) -> Option<&SpatialPlan> {
        match self {
            AnyPlan::Spatial(p) => Some(p),
            AnyPlan::Planar(_) => None,
        }
    }

    /// The plan in the plane, if it is one.
    pub fn planar(&self) -> Option<&Plan> {
        match self {
            AnyPlan::Planar(p) => Some(p),
            AnyPlan::Spatial(_) => None,
        }
    }

    /// The workspace's dimension: 2 or 3.
    pub fn dimension(&self) -> usize {
        match self {
            AnyPlan::Planar(_) => 2,
            AnyPlan::Spatial(_) => 3,
        }
    }
}
