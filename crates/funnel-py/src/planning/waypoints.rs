//! `funnelgen.plan_waypoints` and `funnelgen.WaypointResult`: the waypoint planner with
//! backward chaining (`funnel_rrt::planner::waypoints`, as `funnel plan` runs it on a scene with
//! `waypoints`), without the GIL.

use super::args;
use super::plan::Plan;
use crate::args::{boolean, float, or_default, show, size, type_name};
use crate::error::{fail, planning_error};
use funnel_rrt::planner::waypoints::{plan_waypoints as plan_through, LegReport, WaypointOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// What the waypoint planner found: the plan through the scene's waypoints, its legs (one per
/// waypoint) with their entry levels, whether it is certified, and the search's counts.
#[pyclass(module = "funnelgen", name = "WaypointResult", frozen)]
pub(crate) struct WaypointResult {
    plan: Py<Plan>,
    legs: Vec<LegReport>,
    entry_level: f64,
    certified: bool,
    problems: Vec<String>,
    expansions: usize,
    seconds: f64,
}

#[pymethods]
impl WaypointResult {
    /// The plan (its `stats["planner"]` is `"waypoints"`).
    #[getter]
    fn plan(&self, py: Python<'_>) -> Py<Plan> {
        self.plan.clone_ref(py)
    }

    /// True when every generator is certified and the plan checker found no problem in the
    /// plan (`problems` is empty).
    #[getter]
    fn certified(&self) -> bool {
        self.certified
    }

    /// The level `r₀` of the first funnel at the start within which every start is carried
    /// through every joint by the level rule (1: the whole first funnel).
    #[getter]
    fn entry_level(&self) -> f64 {
        self.entry_level
    }

    /// What the plan checker found in the plan (empty: nothing).
    #[getter]
    fn problems(&self) -> Vec<String> {
        self.problems.clone()
    }

    /// Legs evaluated by the search (each a full validity test).
    #[getter]
    fn legs_evaluated(&self) -> usize {
        self.expansions
    }

    /// Every leg in plan order: dicts with `generator` (index into `generators`), `clock0`
    /// (the generator's clock at the leg's start), `duration` (seconds), `entry_level` and
    /// `path` (the Dubins word's pieces with their lengths, e.g. `"L0.29 S1.00 R0.29"`).
    #[getter]
    fn legs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.legs
            .iter()
            .map(|l| {
                let d = PyDict::new(py);
                d.set_item("generator", l.generator)?;
                d.set_item("clock0", l.clock0)?;
                d.set_item("duration", l.duration)?;
                d.set_item("entry_level", l.entry_level)?;
                d.set_item("path", &l.path)?;
                Ok(d)
            })
            .collect()
    }

    /// Planning time, seconds (the plan's `stats["planning_ms"]` / 1000).
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    fn __repr__(&self) -> String {
        format!(
            "WaypointResult(certified={}, legs={:?}, entry_level={:.6}, problems={}, legs_evaluated={})",
            if self.certified { "True" } else { "False" },
            self.legs.iter().map(|l| l.generator).collect::<Vec<_>>(),
            self.entry_level,
            self.problems.len(),
            self.expansions
        )
    }
}

/// The `turn_widths` argument: an iterable of numbers (their range is the planner's to check).
fn turn_widths(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    const NEED: &str = "a list of numbers ≥ 1 (multiples of the sharpest turn's radius)";
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Err(fail(format!("turn_widths must be {NEED}, got {} {}", type_name(obj), show(obj))));
    }
    let items = obj
        .try_iter()
        .map_err(|_| fail(format!("turn_widths must be {NEED}, got {} {}", type_name(obj), show(obj))))?;
    items.enumerate().map(|(i, w)| float(&format!("turn_widths[{i}]"), &w?)).collect()
}

/// Plans through the scene's `waypoints` in order (the waypoint planner of `funnel plan`, with
/// backward chaining): between two waypoints a leg under one of `generators` follows a
/// curvature-bounded (Dubins) path at a constant acceleration, time-varying generators
/// (accelerating, stopping) placed at clocks where the whole leg lies in their region; legs are
/// chosen from the goal back, each by its entry level, so that every funnel fits into the next
/// under the level rule. `max_dt` is the largest step (seconds, default 0.05), `headings` the
/// number of candidate headings at a waypoint without one (default 16), `turn_widths` the turn
/// radii tried as multiples of the sharpest (default `[1.0, 1.5, 2.5]`), `clocks` the candidate
/// clocks of a time-varying generator over a leg (default 40, both ends added), `max_expansions`
/// the most legs evaluated (default 50000); `allow_uncertified=True` plans with generators whose
/// certificate did not pass (the result is then not certified). Returns a `WaypointResult`,
/// whose plan the plan checker has re-checked (`certified`, `problems`). A failed search (no
/// chain of legs through the waypoints, or none within `max_expansions`) raises `NoPlanFound`
/// (a `FunnelError`, as `plan` does); a scene without waypoints, generators it cannot plan with
/// and a bad argument are each a `FunnelError` with the reason. Runs without holding the GIL.
#[pyfunction]
#[pyo3(
    signature = (scene, generators, *, max_dt = None, headings = None, turn_widths = None, clocks = None, max_expansions = None, allow_uncertified = None),
    text_signature = "(scene, generators, *, max_dt=None, headings=None, turn_widths=None, clocks=None, max_expansions=None, allow_uncertified=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan_waypoints(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    generators: &Bound<'_, PyAny>,
    max_dt: Option<&Bound<'_, PyAny>>,
    headings: Option<&Bound<'_, PyAny>>,
    turn_widths: Option<&Bound<'_, PyAny>>,
    clocks: Option<&Bound<'_, PyAny>>,
    max_expansions: Option<&Bound<'_, PyAny>>,
    allow_uncertified: Option<&Bound<'_, PyAny>>,
) -> PyResult<WaypointResult> {
    let scene = args::planar_scene("plan_waypoints", scene)?;
    let generators = args::generators(generators)?;
    let d = WaypointOptions::default();
    let opts = WaypointOptions {
        max_dt: or_default("max_dt", max_dt, d.max_dt, float)?,
        headings: or_default("headings", headings, d.headings, size)?,
        turn_widths: or_default("turn_widths", turn_widths, d.turn_widths.clone(), |_, o| self::turn_widths(o))?,
        clocks: or_default("clocks", clocks, d.clocks, size)?,
        max_expansions: or_default("max_expansions", max_expansions, d.max_expansions, size)?,
        allow_uncertified: or_default("allow_uncertified", allow_uncertified, d.allow_uncertified, boolean)?,
    };
    // No chain of legs is `plan`'s "no plan found", not bad input.
    let out = py.allow_threads(|| plan_through(&scene, &generators, &opts)).map_err(planning_error)?;
    let seconds = out.plan.stats.planning_ms * 1e-3;
    Ok(WaypointResult {
        plan: Py::new(py, Plan::planar(out.plan, Vec::new()))?,
        legs: out.legs,
        entry_level: out.entry_level,
        certified: out.certified,
        problems: out.problems,
        expansions: out.expansions,
        seconds,
    })
}
