//! `funnelgen.plan`, `funnelgen.plan_many` and `funnelgen.Planner`: the library's planning
//! entry point (`funnel_rrt::ScenePlanner`, as `funnel plan`), which plans a scene with the
//! planner it calls for — the funnel-tree RRT, waypoint chaining or trajectory optimisation —
//! without the GIL, stopped by Ctrl-C; and `funnelgen.PlanOutcome`.

use super::args::{self, Settings};
use super::plan::{Plan, Tree};
use super::scene::Scene;
use crate::error::{err, planning_error, NoPlanFound};
use crate::interrupt::interruptible;
use funnel_core::{CancelFlag, FunnelGenerator};
use funnel_rrt::plan::AnyPlan;
use funnel_rrt::{AnyScene, PlanStats, PlanningError, SceneOptions, SceneOutcome, ScenePlanner};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The keyword arguments of `plan` besides the RRT's options.
const PLAN_NAMED: [&str; 8] =
    ["seed", "time_limit", "shortcut", "allow_uncertified", "record_tree", "dt", "steps", "sequence"];
/// The keyword arguments of `Planner` besides the RRT's options (the seed is `plan`'s).
const PLANNER_NAMED: [&str; 8] =
    ["seed", "time_limit", "shortcut", "allow_uncertified", "record_tree", "dt", "steps", "sequence"];
/// The keyword arguments of `plan_many` besides the RRT's options.
const PLAN_MANY_NAMED: [&str; 6] = ["time_limit", "shortcut", "allow_uncertified", "dt", "steps", "sequence"];

/// The checked problem, in the plane or in space (built without the GIL: the cross-sections
/// take a moment).
fn problem(scene: AnyScene, generators: Vec<FunnelGenerator>, s: &Settings) -> Result<ScenePlanner, PlanningError> {
    ScenePlanner::new(scene, generators, &s.scene)
}

/// The options with the cancel flag that Ctrl-C raises.
fn with_cancel(s: &Settings, cancel: &CancelFlag) -> SceneOptions {
    let mut o = s.scene.clone();
    o.rrt.cancel = Some(cancel.clone());
    o
}

/// What one planning run gave, in either dimension: the plan, the stats, the tree (the RRT's,
/// if recorded; in space its top view), why there is no plan.
struct Outcome {
    plan: Option<AnyPlan>,
    stats: PlanStats,
    tree: Tree,
    failure: Option<String>,
}

/// A planner's outcome as the RRT's: the plan, the stats, why there is none (the stats of
/// another planner are its plan's).
fn as_plan_outcome(o: SceneOutcome) -> Outcome {
    let failure = o.failure();
    match o {
        SceneOutcome::Rrt { outcome, .. } => Outcome {
            plan: outcome.plan.map(AnyPlan::Planar),
            stats: outcome.stats,
            tree: outcome.tree,
            failure: outcome.failure,
        },
        SceneOutcome::Rrt3 { outcome, .. } => Outcome {
            plan: outcome.plan.map(AnyPlan::Spatial),
            stats: outcome.stats,
            tree: outcome.tree,
            failure: outcome.failure,
        },
        other => {
            let plan = other.plan().cloned();
            let stats = plan
                .as_ref()
                .map(|p| p.stats.clone())
                .unwrap_or_else(|| PlanStats { planner: other.kind().as_str().into(), ..PlanStats::default() });
            Outcome { plan: plan.map(AnyPlan::Planar), stats, tree: Vec::new(), failure }
        }
    }
}

/// Why no plan was found, with the seed and the search's counts.
fn no_plan_message(stats: &PlanStats, failure: Option<&str>) -> String {
    format!(
        "no plan found with seed {}: {} ({} samples drawn, {} nodes, {} collision checks, {:.1} ms)",
        stats.seed,
        failure.unwrap_or("the search ended without reaching the goal"),
        stats.iterations,
        stats.nodes,
        stats.collision_checks,
        stats.planning_ms
    )
}

/// Plans in `scene` (as `funnel plan`, docs/GUIDE.md §5) with the planner the scene calls for:
/// the funnel-tree RRT for a scene in the position plane or in space (a workspace of 6
/// numbers: the funnel's cross-sections are ellipsoids), waypoint chaining for a planar one
/// with `waypoints`, trajectory optimisation for one with `coords` (the plan's
/// `stats["planner"]` says which). Uses one `FunnelGenerator` or a sequence of them (of one system; the planners
/// switch between them where the switching test allows). Returns the `Plan`; raises
/// `NoPlanFound` (a `FunnelError`) with the reason, the seed and the samples drawn when none
/// is found within `time_limit` seconds or `max_iterations` samples.
///
/// Keyword arguments: `seed` (every random choice: the same inputs and seed give the same
/// plan), `time_limit` (seconds), `shortcut` (straighten the path found), `allow_uncertified`
/// (plan with generators whose certificate did not pass; such a plan is not `certified`),
/// `record_tree` (keep the tree in `Plan.tree`, drawn by `to_svg`), and the planner's options
/// `max_iterations` (200000), `goal_bias` (0.1), `max_edge_length` (2.5 m of path),
/// `sample_spacing` (0.05 m), `heading_weight` (4 turning radii), `cruise_speed` (None: the
/// region's top speed), `switch_bias` (0.3) and `lead_bias` (None: 0 in the plane, 0.5 in space); for the other planners `dt` (the step, seconds),
/// and for trajectory optimisation `steps` and `sequence` (generator indices, e.g. `[0, 1, 0]`;
/// default: every sequence of up to three stretches). `None` leaves an option at its default; an
/// unknown name, a value of the wrong type or out of range, a malformed scene and a problem
/// the planner refuses (generators of different systems, a start outside the first funnel, a
/// goal smaller than every funnel, …) are `FunnelError`s saying what is wrong.
///
/// Runs without holding the GIL; Ctrl-C stops it within 32 samples and raises
/// `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(
    signature = (scene, generators, **options),
    text_signature = "(scene, generators, *, seed=1, time_limit=10.0, shortcut=True, allow_uncertified=False, record_tree=False, **options)"
)]
pub(crate) fn plan(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    generators: &Bound<'_, PyAny>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    let scene = args::scene(scene)?;
    let generators = args::generators(generators)?;
    let settings = args::settings("plan", &PLAN_NAMED, options)?;
    let cancel = CancelFlag::new();
    let opts = with_cancel(&settings, &cancel);
    let outcome = interruptible(py, &cancel, || {
        let planner = problem(scene, generators, &settings)?;
        planner.plan(&opts)
    })?
    .map_err(planning_error)?;
    plan_or_raise(as_plan_outcome(outcome))
}

/// The plan of an outcome, or `NoPlanFound` with the reason, the seed and the search's counts.
fn plan_or_raise(outcome: Outcome) -> PyResult<Plan> {
    match outcome.plan {
        Some(p) => Ok(Plan::new(p, outcome.tree)),
        None => Err(NoPlanFound::new_err(no_plan_message(&outcome.stats, outcome.failure.as_deref()))),
    }
}

/// One search per seed on `problem`, in order, until `cancel` is raised (the work of
/// `plan_many` and `Planner.plan_many`, run without the GIL).
fn plan_seeds(
    problem: &ScenePlanner,
    opts: &SceneOptions,
    seeds: &[u64],
    cancel: &CancelFlag,
) -> Result<Vec<Outcome>, PlanningError> {
    let mut out = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        if cancel.is_cancelled() {
            break;
        }
        let mut o = opts.clone();
        o.rrt.seed = seed;
        let mut outcome = as_plan_outcome(problem.plan(&o)?);
        outcome.stats.seed = seed;
        out.push(outcome);
    }
    Ok(out)
}

/// The searches' outcomes as Python `PlanOutcome`s.
fn to_outcomes(py: Python<'_>, outcomes: Vec<Outcome>) -> PyResult<Vec<PlanOutcome>> {
    outcomes
        .into_iter()
        .map(|o| {
            let plan = o.plan.map(|p| Py::new(py, Plan::new(p, o.tree))).transpose()?;
            Ok(PlanOutcome { plan, stats: o.stats, failure: o.failure })
        })
        .collect()
}

/// Plans once for every seed of `seeds` (as `funnel plan --runs`), one after the other, and
/// returns one `PlanOutcome` per seed, in order: a failed search is an outcome with no plan
/// and the reason, not an exception. The problem is checked once; all the runs happen in one
/// call without the GIL, with no Python in between. The keyword arguments are those of `plan`
/// but `seed` and `record_tree`.
///
/// Runs without holding the GIL; Ctrl-C stops it within 32 samples of the run in progress and
/// raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(
    signature = (scene, generators, seeds, **options),
    text_signature = "(scene, generators, seeds, *, time_limit=10.0, shortcut=True, allow_uncertified=False, **options)"
)]
pub(crate) fn plan_many(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    generators: &Bound<'_, PyAny>,
    seeds: &Bound<'_, PyAny>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<PlanOutcome>> {
    let scene = args::scene(scene)?;
    let generators = args::generators(generators)?;
    let seeds = args::seeds(seeds)?;
    let settings = args::settings("plan_many", &PLAN_MANY_NAMED, options)?;
    let cancel = CancelFlag::new();
    let opts = with_cancel(&settings, &cancel);
    let outcomes = interruptible(py, &cancel, || {
        let problem = problem(scene, generators, &settings)?;
        plan_seeds(&problem, &opts, &seeds, &cancel)
    })?
    .map_err(planning_error)?;
    to_outcomes(py, outcomes)
}

/// A `PlanOutcome` for pickling: the plan, the stats' JSON, the failure.
type OutcomeState = (Option<Py<Plan>>, String, Option<String>);

/// One planning run of `plan_many`: the plan (or `None`), the search's stats, and why it
/// failed (or `None`).
#[pyclass(module = "funnelgen", name = "PlanOutcome", frozen)]
pub(crate) struct PlanOutcome {
    /// The plan, or `None` when none was found.
    #[pyo3(get)]
    plan: Option<Py<Plan>>,
    stats: PlanStats,
    /// Why no plan was found (`no plan within N samples`, `no plan within the time limit of
    /// T s`), or `None`.
    #[pyo3(get)]
    failure: Option<String>,
}

#[pymethods]
impl PlanOutcome {
    /// True when a plan was found.
    #[getter]
    fn success(&self) -> bool {
        self.plan.is_some()
    }

    /// The search's stats: `seed`, `planning_ms`, `nodes`, `collision_checks`, `iterations`,
    /// `duration_before_shortcut`, `planner` (also in `plan.stats` when there is a plan).
    #[getter]
    fn stats(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &serde_json::to_value(&self.stats).map_err(err)?)
    }

    /// Pickling: rebuilt from the plan, the stats' JSON and the failure.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, OutcomeState)> {
        let py = slf.py();
        let s = slf.get();
        let stats = serde_json::to_string(&s.stats).map_err(err)?;
        let ctor = py.get_type::<PlanOutcome>().getattr("_from_state")?.unbind();
        Ok((ctor, (s.plan.as_ref().map(|p| p.clone_ref(py)), stats, s.failure.clone())))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _from_state(plan: Option<Py<Plan>>, stats: &str, failure: Option<String>) -> PyResult<Self> {
        Ok(Self { plan, stats: serde_json::from_str(stats).map_err(err)?, failure })
    }

    fn __repr__(&self) -> String {
        match &self.plan {
            Some(p) => format!(
                "PlanOutcome(success=True, seed={}, duration={:.3}, planning_ms={:.2})",
                self.stats.seed,
                p.get().duration_s(),
                self.stats.planning_ms
            ),
            None => format!(
                "PlanOutcome(success=False, seed={}, failure={:?}, planning_ms={:.2})",
                self.stats.seed,
                self.failure.as_deref().unwrap_or(""),
                self.stats.planning_ms
            ),
        }
    }
}

/// A planning problem checked once and planned many times (OMPL's `SimpleSetup`): the scene,
/// the generators and the options of `plan`, with the problem built — generators checked
/// against one another and the scene, cross-sections and the obstacle index made — at
/// construction, so that each `plan(seed)` pays for the search alone.
#[pyclass(module = "funnelgen", name = "Planner", frozen)]
pub(crate) struct Planner {
    problem: ScenePlanner,
    settings: Settings,
    certified: bool,
    system: String,
    generators: usize,
    obstacles: usize,
}

#[pymethods]
impl Planner {
    /// Builds and checks the problem: `scene`, one `FunnelGenerator` or a sequence of them, and
    /// the keyword arguments of `plan` but `seed` (the planner's options, `time_limit`,
    /// `shortcut`, `allow_uncertified`, `record_tree`). Refusals are `FunnelError`s, as for
    /// `plan`.
    #[new]
    #[pyo3(signature = (scene, generators, **options))]
    fn new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        generators: &Bound<'_, PyAny>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let scene = args::scene(scene)?;
        let generators = args::generators(generators)?;
        let settings = args::settings("Planner", &PLANNER_NAMED, options)?;
        let certified = generators.iter().all(|g| g.certificate.is_certified());
        let (system, n, obstacles) =
            (generators[0].system.name.clone(), generators.len(), Scene::obstacle_count(&scene));
        let problem = py.allow_threads(|| problem(scene, generators, &settings)).map_err(planning_error)?;
        Ok(Self { problem, settings, certified, system, generators: n, obstacles })
    }

    /// The planner the scene calls for: `"rrt"`, `"waypoints"` or `"trajopt"`.
    #[getter]
    fn planner(&self) -> &'static str {
        self.problem.kind().as_str()
    }

    /// Plans with `seed` (as `funnelgen.plan`): the `Plan`, or `NoPlanFound` with the reason.
    /// Runs without holding the GIL; Ctrl-C stops it within 32 samples.
    #[pyo3(signature = (seed = None))]
    fn plan(&self, py: Python<'_>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Plan> {
        let seed = crate::args::or_default("seed", seed, self.settings.scene.rrt.seed, crate::args::uint)?;
        let cancel = CancelFlag::new();
        let mut opts = with_cancel(&self.settings, &cancel);
        opts.rrt.seed = seed;
        let outcome = interruptible(py, &cancel, || self.problem.plan(&opts))?.map_err(planning_error)?;
        plan_or_raise(as_plan_outcome(outcome))
    }

    /// Plans once per seed of `seeds` (as `funnelgen.plan_many`), in one call without the GIL.
    fn plan_many(&self, py: Python<'_>, seeds: &Bound<'_, PyAny>) -> PyResult<Vec<PlanOutcome>> {
        let seeds = args::seeds(seeds)?;
        let cancel = CancelFlag::new();
        let opts = with_cancel(&self.settings, &cancel);
        let outcomes = interruptible(py, &cancel, || plan_seeds(&self.problem, &opts, &seeds, &cancel))?
            .map_err(planning_error)?;
        to_outcomes(py, outcomes)
    }

    /// True if every generator is certified (a plan made with an uncertified one never is).
    #[getter]
    fn certified(&self) -> bool {
        self.certified
    }

    fn __repr__(&self) -> String {
        format!(
            "Planner(system={:?}, planner={:?}, generators={}, obstacles={}, certified={})",
            self.system,
            self.planner(),
            self.generators,
            self.obstacles,
            self.certified
        )
    }
}
