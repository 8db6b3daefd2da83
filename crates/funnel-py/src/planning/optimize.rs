//! `funnelgen.optimize` and `funnelgen.TrajoptResult`: trajectory optimisation for linear
//! reference models in a scene in state coordinates (as `funnel plan` on a scene with
//! `coords`, docs/GUIDE.md §5), without the GIL.

use super::args;
use super::plan::Plan;
use crate::args::{float, size, type_name};
use crate::error::{err, fail};
use funnel_rrt::{search_sequences, search_switch_times, SearchOutcome, TrajoptOptions, TrajoptProblem};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What trajectory optimisation found: the best schedule's plan (or none), whether every
/// joint passes the switching rule, and the search's counts.
#[pyclass(module = "funnelgen", name = "TrajoptResult", frozen)]
pub(crate) struct TrajoptResult {
    plan: Option<Py<Plan>>,
    out: SearchOutcome,
}

#[pymethods]
impl TrajoptResult {
    /// The best plan (least effort), or None when no schedule is feasible.
    #[getter]
    fn plan(&self, py: Python<'_>) -> Option<Py<Plan>> {
        self.plan.as_ref().map(|p| p.clone_ref(py))
    }

    /// True when a plan was found and every joint passes the level rule (its switches are
    /// sound) and every generator is certified.
    #[getter]
    fn certified(&self) -> bool {
        self.out.best.as_ref().is_some_and(|b| b.certified)
    }

    /// The best schedule's generator sequence (indices into `generators`), or None.
    #[getter]
    fn sequence(&self) -> Option<Vec<usize>> {
        self.out.best.as_ref().map(|b| b.schedule.sequence.clone())
    }

    /// The best schedule's switch steps, or None.
    #[getter]
    fn switch_steps(&self) -> Option<Vec<usize>> {
        self.out.best.as_ref().map(|b| b.schedule.switch_steps.clone())
    }

    /// The effort `h Σ|u_r|²` of the best plan, or None.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.out.best.as_ref().and_then(|b| b.cost)
    }

    /// Clarabel's solve time of the best schedule, seconds (None without a plan).
    #[getter]
    fn qp_time(&self) -> Option<f64> {
        self.out.best.as_ref().map(|b| b.solve_time)
    }

    /// Every joint of the best plan: dicts with `step`, `time`, `from`, `to`,
    /// `inclusion_ratio`, `level_before`, `level_after` and `passes`.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let Some(b) = &self.out.best else { return Ok(vec![]) };
        b.joints
            .iter()
            .map(|j| {
                let d = PyDict::new(py);
                d.set_item("step", j.step)?;
                d.set_item("time", j.time)?;
                d.set_item("from", j.from)?;
                d.set_item("to", j.to)?;
                d.set_item("inclusion_ratio", j.inclusion_ratio)?;
                d.set_item("level_before", j.level_before)?;
                d.set_item("level_after", j.level_after)?;
                d.set_item("passes", j.can_switch)?;
                Ok(d)
            })
            .collect()
    }

    /// Every sequence tried and whether some switch steps made it feasible.
    #[getter]
    fn sequences(&self) -> Vec<(Vec<usize>, bool)> {
        self.out.sequences.clone()
    }

    /// Schedules solved.
    #[getter]
    fn schedules(&self) -> usize {
        self.out.schedules
    }

    /// QPs solved.
    #[getter]
    fn qps(&self) -> usize {
        self.out.qps
    }

    /// Wall-clock time of the search, seconds.
    #[getter]
    fn seconds(&self) -> f64 {
        self.out.wall_ms * 1e-3
    }

    fn __repr__(&self) -> String {
        format!(
            "TrajoptResult(found={}, certified={}, sequence={:?}, switch_steps={:?}, cost={:?}, qps={})",
            self.out.best.is_some(),
            self.certified(),
            self.sequence(),
            self.switch_steps(),
            self.cost(),
            self.out.qps
        )
    }
}

/// Trajectory optimisation in a scene with `coords = ["t", state]` for generators of a linear
/// reference model (the pendulum): one Clarabel QP per schedule, a search over switch steps for
/// `sequence` (indices into `generators`, e.g. `[0, 1, 0]`) or, without it, over every sequence
/// of up to three stretches (at most three generators). `dt` is the step (seconds) and `steps`
/// the number of steps (None: the first that ends in the goal's time range). Switching back
/// between generators is sound only with their shells (`FunnelGenerator.with_shell`); the
/// result says whether every joint passes (`certified`). Returns a `TrajoptResult` (its `plan`
/// is None when nothing is feasible: infeasibility is a result, not an error); a scene or
/// generators the optimiser cannot plan with are a `FunnelError` with the reason. Runs without
/// holding the GIL.
#[pyfunction]
#[pyo3(signature = (scene, generators, *, sequence = None, dt = None, steps = None))]
pub(crate) fn optimize(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    generators: &Bound<'_, PyAny>,
    sequence: Option<&Bound<'_, PyAny>>,
    dt: Option<&Bound<'_, PyAny>>,
    steps: Option<&Bound<'_, PyAny>>,
) -> PyResult<TrajoptResult> {
    let scene = args::planar_scene("optimize", scene)?;
    let generators = args::generators(generators)?;
    let n = generators.len();
    let sequence = match sequence.filter(|s| !s.is_none()) {
        None => None,
        Some(s) => {
            let items = s
                .try_iter()
                .map_err(|_| fail(format!("sequence must be a list of generator indices, got {}", type_name(s))))?;
            let mut out = Vec::new();
            for (i, item) in items.enumerate() {
                let g = size(&format!("sequence[{i}]"), &item?)?;
                if g >= n {
                    return Err(fail(format!("sequence[{i}] = {g}: there are {n} generators (counted from 0)")));
                }
                out.push(g);
            }
            if out.is_empty() {
                return Err(fail("sequence is empty; it needs at least one generator index"));
            }
            Some(out)
        }
    };
    let mut opts = TrajoptOptions::default();
    if let Some(d) = dt.filter(|d| !d.is_none()) {
        opts.dt = float("dt", d)?;
    }
    if let Some(s) = steps.filter(|s| !s.is_none()) {
        opts.steps = Some(size("steps", s)?);
    }
    let out = py
        .allow_threads(|| -> Result<SearchOutcome, funnel_rrt::PlanningError> {
            let problem = TrajoptProblem::new(scene, generators, &opts)?;
            Ok(match &sequence {
                Some(seq) => search_switch_times(&problem, seq, &opts),
                None => search_sequences(&problem, 3, &opts)?,
            })
        })
        .map_err(err)?;
    let plan =
        out.best.as_ref().and_then(|b| b.plan.clone()).map(|p| Py::new(py, Plan::planar(p, Vec::new()))).transpose()?;
    Ok(TrajoptResult { plan, out })
}
