//! One planning entry point: a scene and its generators in, a plan out, with the planner the
//! scene calls for chosen in one place ([`PlannerKind::for_scene`]).
//!
//! | the scene has | the planner |
//! | --- | --- |
//! | `coords` (obstacles in state coordinates over time, e.g. `["t", "theta"]`) | trajectory optimisation ([`super::trajopt`]): one QP per schedule of generators, for a linear reference model |
//! | `waypoints` | waypoint chaining ([`super::waypoints`]): legs chosen backwards from the goal, for a model with exact pose-to-pose steering |
//! | neither | the funnel-tree RRT ([`super::rrt`]) with shortcutting, for any reference model |
//! | a 3D workspace (a [`SpatialScene`]) | the funnel-tree RRT in space, the funnel's cross-section an ellipsoid |
//!
//! [`ScenePlanner::new`] checks the problem once (the costly part: cross-sections, outer
//! ellipses, the reference model), [`ScenePlanner::plan`] plans, as often as asked (the RRT with
//! another seed each time). [`plan_scene`] is both in one call. The command line's
//! `funnel plan` and the Python package's `funnelgen.plan_scene` go through here.

use super::trajopt::{search_sequences, search_switch_times, SearchOutcome, TrajoptOptions, TrajoptProblem};
use super::waypoints::{plan_waypoints, WaypointOptions, WaypointOutcome};
use super::{PlanOutcome, PlannerOptions};
use crate::plan::{Plan, SpatialPlan};
use crate::problem::{PlanningError, Problem, ProblemOptions, SpatialProblem};
use crate::scene::{AnyScene, Scene, SpatialScene};
use funnel_core::FunnelGenerator;

/// The planner a scene calls for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    /// The funnel-tree RRT.
    Rrt,
    /// Waypoint chaining.
    Waypoints,
    /// Trajectory optimisation.
    Trajopt,
}

impl PlannerKind {
    /// The planner for a scene of either dimension: the RRT in space, else as
    /// [`PlannerKind::for_scene`].
    pub fn for_any(scene: &AnyScene) -> Self {
        match scene {
            AnyScene::Planar(s) => Self::for_scene(s),
            AnyScene::Spatial(_) => PlannerKind::Rrt,
        }
    }

    /// The planner for `scene` (the table in the module doc): trajectory optimisation for a
    /// scene in state coordinates, waypoint chaining for one with waypoints, else the RRT.
    pub fn for_scene(scene: &Scene) -> Self {
        if scene.coords.is_some() {
            PlannerKind::Trajopt
        } else if !scene.waypoints.is_empty() {
            PlannerKind::Waypoints
        } else {
            PlannerKind::Rrt
        }
    }

    /// `"rrt"`, `"waypoints"` or `"trajopt"` (the plan file's `stats.planner`).
    pub fn as_str(self) -> &'static str {
        match self {
            PlannerKind::Rrt => "rrt",
            PlannerKind::Waypoints => "waypoints",
            PlannerKind::Trajopt => "trajopt",
        }
    }
}

/// Options of every planner; each uses its own part.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// The RRT's options (its seed among them).
    pub rrt: PlannerOptions,
    /// Waypoint chaining's options.
    pub waypoints: WaypointOptions,
    /// Trajectory optimisation's options.
    pub trajopt: TrajoptOptions,
    /// Trajectory optimisation: the generator sequence, as indices into the generators;
    /// `None`: search every sequence of up to [`SceneOptions::max_stretches`] stretches.
    pub sequence: Option<Vec<usize>>,
    /// Trajectory optimisation: the longest sequence searched.
    pub max_stretches: usize,
    /// Plan with generators whose certificate did not pass (the plan is then never reported
    /// as certified).
    pub allow_uncertified: bool,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            rrt: PlannerOptions::default(),
            waypoints: WaypointOptions::default(),
            trajopt: TrajoptOptions::default(),
            sequence: None,
            max_stretches: 3,
            allow_uncertified: false,
        }
    }
}

/// What a planner produced.
#[derive(Clone, Debug)]
pub enum SceneOutcome {
    /// The RRT's outcome, and whether every generator is certified.
    Rrt {
        /// The plan (if found), its counts and timings, the tree if recorded.
        outcome: PlanOutcome,
        /// True if every generator is certified.
        certified: bool,
    },
    /// The RRT's outcome in space, and whether every generator is certified.
    Rrt3 {
        /// The plan (if found), its counts and timings.
        outcome: PlanOutcome<SpatialScene>,
        /// True if every generator is certified.
        certified: bool,
    },
    /// Waypoint chaining's outcome, or why no chain was found.
    Waypoints {
        /// The plan with its legs, if a chain was found.
        outcome: Option<WaypointOutcome>,
        /// Why there is no plan, if there is none.
        failure: Option<String>,
    },
    /// Trajectory optimisation's search and its best schedule.
    Trajopt(SearchOutcome),
}

impl SceneOutcome {
    /// The planner that ran.
    pub fn kind(&self) -> PlannerKind {
        match self {
            SceneOutcome::Rrt { .. } | SceneOutcome::Rrt3 { .. } => PlannerKind::Rrt,
            SceneOutcome::Waypoints { .. } => PlannerKind::Waypoints,
            SceneOutcome::Trajopt(_) => PlannerKind::Trajopt,
        }
    }

    /// The plan in the plane, if one was found (a plan in space is [`Self::spatial_plan`]).
    pub fn plan(&self) -> Option<&Plan> {
        match self {
            SceneOutcome::Rrt { outcome, .. } => outcome.plan.as_ref(),
            SceneOutcome::Rrt3 { .. } => None,
            SceneOutcome::Waypoints { outcome, .. } => outcome.as_ref().map(|o| &o.plan),
            SceneOutcome::Trajopt(s) => s.best.as_ref().and_then(|b| b.plan.as_ref()),
        }
    }

    /// The plan in space, if one was found.
    pub fn spatial_plan(&self) -> Option<&SpatialPlan> {
        match self {
            SceneOutcome::Rrt3 { outcome, .. } => outcome.plan.as_ref(),
            _ => None,
        }
    }

    /// True if a plan was found, every generator it may use is certified and the planner's own
    /// check of it passed (waypoint chaining re-checks its plan; trajectory optimisation checks
    /// every joint). A certified plan is one `check_plan` passes; a plan of uncertified
    /// generators is never certified.
    pub fn certified(&self) -> bool {
        match self {
            SceneOutcome::Rrt { outcome, certified } => *certified && outcome.plan.is_some(),
            SceneOutcome::Rrt3 { outcome, certified } => *certified && outcome.plan.is_some(),
            SceneOutcome::Waypoints { outcome, .. } => outcome.as_ref().is_some_and(|o| o.certified),
            SceneOutcome::Trajopt(s) => s.best.as_ref().is_some_and(|b| b.certified && b.plan.is_some()),
        }
    }

    /// Why no plan was found, if none was.
    pub fn failure(&self) -> Option<String> {
        match self {
            SceneOutcome::Rrt { outcome, .. } => {
                outcome.plan.is_none().then(|| outcome.failure.clone().unwrap_or_else(|| "no plan".into()))
            }
            SceneOutcome::Rrt3 { outcome, .. } => {
                outcome.plan.is_none().then(|| outcome.failure.clone().unwrap_or_else(|| "no plan".into()))
            }
            SceneOutcome::Waypoints { failure, .. } => failure.clone(),
            SceneOutcome::Trajopt(s) => s.best.is_none().then(|| "no schedule of the generators is feasible".into()),
        }
    }
}

/// The problem a scene calls for, checked once.
#[derive(Debug)]
enum Prepared {
    Rrt(Problem),
    Rrt3(SpatialProblem),
    Waypoints(Scene, Vec<FunnelGenerator>),
    Trajopt(TrajoptProblem),
}

/// A scene's planning problem, checked, ready to plan (see the module doc).
#[derive(Debug)]
pub struct ScenePlanner {
    prepared: Prepared,
}

impl ScenePlanner {
    /// Checks the scene (of either dimension: a [`Scene`], a [`SpatialScene`] or an
    /// [`AnyScene`]) and the generators for the planner the scene calls for; every refusal says
    /// why (a scene the planner cannot plan, a generator it cannot use, a start outside the
    /// first funnel, a reference model it cannot steer, …).
    pub fn new(
        scene: impl Into<AnyScene>,
        generators: Vec<FunnelGenerator>,
        opts: &SceneOptions,
    ) -> Result<Self, PlanningError> {
        let scene = match scene.into() {
            AnyScene::Planar(s) => s,
            AnyScene::Spatial(s) => {
                let p = Problem::new(s, generators, ProblemOptions { allow_uncertified: opts.allow_uncertified })?;
                return Ok(Self { prepared: Prepared::Rrt3(p) });
            }
        };
        let prepared = match PlannerKind::for_scene(&scene) {
            PlannerKind::Rrt => Prepared::Rrt(Problem::new(
                scene,
                generators,
                ProblemOptions { allow_uncertified: opts.allow_uncertified },
            )?),
            PlannerKind::Waypoints => {
                scene.validate()?;
                Prepared::Waypoints(scene, generators)
            }
            PlannerKind::Trajopt => {
                if let Some(g) = opts.sequence.as_ref().and_then(|s| s.iter().find(|&&g| g >= generators.len())) {
                    return Err(PlanningError::Option {
                        name: "sequence",
                        message: format!("names generator {g}; there are {} (counted from 0)", generators.len()),
                    });
                }
                Prepared::Trajopt(TrajoptProblem::new(scene, generators, &opts.trajopt)?)
            }
        };
        Ok(Self { prepared })
    }

    /// The planner this scene calls for.
    pub fn kind(&self) -> PlannerKind {
        match self.prepared {
            Prepared::Rrt(_) | Prepared::Rrt3(_) => PlannerKind::Rrt,
            Prepared::Waypoints(..) => PlannerKind::Waypoints,
            Prepared::Trajopt(_) => PlannerKind::Trajopt,
        }
    }

    /// The RRT's checked problem, for an RRT scene.
    pub fn rrt_problem(&self) -> Option<&Problem> {
        match &self.prepared {
            Prepared::Rrt(p) => Some(p),
            _ => None,
        }
    }

    /// The RRT's checked problem in space, for a 3D scene.
    pub fn spatial_problem(&self) -> Option<&SpatialProblem> {
        match &self.prepared {
            Prepared::Rrt3(p) => Some(p),
            _ => None,
        }
    }

    /// Trajectory optimisation's checked problem, for a scene in state coordinates.
    pub fn trajopt_problem(&self) -> Option<&TrajoptProblem> {
        match &self.prepared {
            Prepared::Trajopt(p) => Some(p),
            _ => None,
        }
    }

    /// Plans with `opts` (the RRT with `opts.rrt.seed`).
    pub fn plan(&self, opts: &SceneOptions) -> Result<SceneOutcome, PlanningError> {
        Ok(match &self.prepared {
            Prepared::Rrt(problem) => {
                SceneOutcome::Rrt { outcome: super::plan(problem, &opts.rrt)?, certified: problem.certified }
            }
            Prepared::Rrt3(problem) => {
                SceneOutcome::Rrt3 { outcome: super::plan(problem, &opts.rrt)?, certified: problem.certified }
            }
            Prepared::Waypoints(scene, generators) => {
                let w = WaypointOptions { allow_uncertified: opts.allow_uncertified, ..opts.waypoints.clone() };
                match plan_waypoints(scene, generators, &w) {
                    Ok(o) => SceneOutcome::Waypoints { outcome: Some(o), failure: None },
                    Err(PlanningError::NotFound(why)) => SceneOutcome::Waypoints { outcome: None, failure: Some(why) },
                    Err(e) => return Err(e),
                }
            }
            Prepared::Trajopt(problem) => SceneOutcome::Trajopt(match &opts.sequence {
                Some(seq) => search_switch_times(problem, seq, &opts.trajopt),
                None => search_sequences(problem, opts.max_stretches, &opts.trajopt)?,
            }),
        })
    }
}

/// Plans `scene` with `generators` once, with the planner the scene calls for
/// ([`ScenePlanner::new`], then [`ScenePlanner::plan`]).
pub fn plan_scene(
    scene: impl Into<AnyScene>,
    generators: Vec<FunnelGenerator>,
    opts: &SceneOptions,
) -> Result<SceneOutcome, PlanningError> {
    ScenePlanner::new(scene, generators, opts)?.plan(opts)
}
