//! `funnelgen.CheckReport`: what `Plan.check` (the `funnel check-plan` command) found.

use crate::arrays::mat2;
use numpy::PyArray2;
use pyo3::prelude::*;

/// The positions of one closed-loop run, `(plan time, [x, y])`.
pub(super) type Run = Vec<(f64, [f64; 2])>;

/// `Plan.check`: the plan re-checked from its data alone (the reference re-integrated,
/// admissibility, the funnel against the scene at sub-steps, switching at the joints, the goal,
/// the start), then closed-loop runs of the true system from the true start and from states on
/// and inside the first funnel, under worst-case and random disturbances.
#[pyclass(module = "funnelgen", name = "CheckReport", frozen)]
pub(crate) struct CheckReport {
    /// Every problem found in the plan itself (empty: it is consistent and safe).
    #[pyo3(get)]
    problems: Vec<String>,
    /// Largest difference between a stored and a re-integrated reference state.
    #[pyo3(get)]
    reference_error: f64,
    /// Those differences and the jumps at the joints summed over the whole plan (the tolerance
    /// 1e-6 holds for the sum).
    #[pyo3(get)]
    reference_drift: f64,
    /// Generators whose proof was re-checked without a solver (as `funnel check`) and passed.
    #[pyo3(get)]
    proofs_checked: usize,
    /// Sub-samples whose funnel was tested against the scene.
    #[pyo3(get)]
    scene_samples: u64,
    /// Closed-loop runs of the true system.
    #[pyo3(get)]
    trials: u64,
    /// Runs that left the funnel.
    #[pyo3(get)]
    funnel_escapes: u64,
    /// Runs whose true position met an obstacle present at the time or left the workspace.
    #[pyo3(get)]
    collisions: u64,
    /// Runs that did not end in the goal.
    #[pyo3(get)]
    goal_misses: u64,
    /// Largest ratio over all runs and samples of `V̂/β` to the switching rule's level bound
    /// (the bound is 1 where no shell applies: then `V̂/β` itself).
    #[pyo3(get)]
    max_level: f64,
    /// The level of the first funnel the runs start on and inside (the largest the switching
    /// rule accepts): always for a scene in state coordinates, otherwise when it is below 1;
    /// None: the runs start on and inside the whole first funnel.
    #[pyo3(get)]
    start_level: Option<f64>,
    /// Wall-clock seconds.
    #[pyo3(get)]
    seconds: f64,
    /// The kept runs (drawn by `Plan.to_svg` and `Plan.to_mcap` when given this report).
    pub(super) runs: Vec<Run>,
}

/// Everything of a report, for pickling.
type State = ((Vec<String>, f64, f64, usize), u64, u64, u64, u64, u64, f64, Option<f64>, f64, Vec<Run>);

impl CheckReport {
    pub(super) fn new(r: funnel_rrt::CheckReport) -> Self {
        Self {
            problems: r.problems,
            reference_error: r.reference_error,
            reference_drift: r.reference_drift,
            proofs_checked: r.proofs_checked,
            scene_samples: r.scene_samples,
            trials: r.trials,
            funnel_escapes: r.funnel_escapes,
            collisions: r.collisions,
            goal_misses: r.goal_misses,
            max_level: r.max_level,
            start_level: r.start_level,
            seconds: r.seconds,
            runs: r.runs,
        }
    }
}

#[pymethods]
impl CheckReport {
    /// True when the plan is consistent and safe and no run left the funnel, collided or
    /// missed the goal (`funnel check-plan` exits with 0).
    #[getter]
    fn passed(&self) -> bool {
        self.problems.is_empty() && self.funnel_escapes == 0 && self.collisions == 0 && self.goal_misses == 0
    }

    /// The kept closed-loop runs (at most `keep_runs`), each a `(T, 3)` array of rows
    /// `[t, x, y]`: plan time and the true position.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.runs.iter().map(|r| mat2(py, r.len(), 3, r.iter().flat_map(|(t, p)| [*t, p[0], p[1]]).collect())).collect()
    }

    /// Pickling: rebuilt from its fields.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (State,))> {
        let s = slf.get();
        let state = (
            (s.problems.clone(), s.reference_error, s.reference_drift, s.proofs_checked),
            s.scene_samples,
            s.trials,
            s.funnel_escapes,
            s.collisions,
            s.goal_misses,
            s.max_level,
            s.start_level,
            s.seconds,
            s.runs.clone(),
        );
        Ok((slf.py().get_type::<CheckReport>().getattr("_from_state")?.unbind(), (state,)))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _from_state(state: State) -> Self {
        let (
            (problems, reference_error, reference_drift, proofs_checked),
            scene_samples,
            trials,
            funnel_escapes,
            collisions,
            goal_misses,
            max_level,
            start_level,
            seconds,
            runs,
        ) = state;
        Self {
            problems,
            reference_error,
            reference_drift,
            proofs_checked,
            scene_samples,
            trials,
            funnel_escapes,
            collisions,
            goal_misses,
            max_level,
            start_level,
            seconds,
            runs,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "CheckReport(passed={}, problems={}, trials={}, funnel_escapes={}, collisions={}, goal_misses={}, max_level={:.4}, seconds={:.2})",
            if self.passed() { "True" } else { "False" },
            self.problems.len(),
            self.trials,
            self.funnel_escapes,
            self.collisions,
            self.goal_misses,
            self.max_level,
            self.seconds
        )
    }
}
