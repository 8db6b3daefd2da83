//! `funnelgen.Plan`: a plan file (`funnelgen.plan/1`) in memory, its reference as numpy arrays,
//! its funnel cross-sections, its re-check (`funnel check-plan`) and its pictures.

use super::check::CheckReport;
use super::scene::Scene;
use crate::args;
use crate::arrays::{arr3, mat2, vec1};
use crate::error::{err, fail, plan_error};
use crate::generator::FunnelGenerator;
use crate::interrupt::interruptible;
use funnel_core::CancelFlag;
use funnel_rrt::export::{mcap::write_mcap, svg, PlanView};
use funnel_rrt::{check_plan, CheckOptions, Ellipse};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The edges of the planner's tree as polylines of positions.
pub(super) type Tree = Vec<Vec<[f64; 2]>>;

/// A plan: the scene, every generator used, and the reference in segments (the
/// `funnelgen.plan/1` file of docs/GUIDE.md §5), with the planner's tree when it was asked to
/// record it. A plan is self-contained: `check` re-derives its safety from it alone.
#[pyclass(module = "funnelgen", name = "Plan", frozen)]
pub(crate) struct Plan {
    pub(super) data: funnel_rrt::Plan,
    /// The planner's tree (empty unless planned with `record_tree=True`).
    tree: Tree,
}

/// `Plan.sections()`: times `(K,)`, centres `(K, 2)`, shapes `(K, 2, 2)`.
type Sections<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>);

/// Every reference sample in time order as `(plan time, segment, step)`; none for a plan
/// without segments (a start already in the goal), which `Plan::samples` does not expect.
fn samples(p: &funnel_rrt::Plan) -> Vec<(f64, usize, usize)> {
    if p.segments.is_empty() {
        Vec::new()
    } else {
        p.samples().collect()
    }
}

impl Plan {
    pub(super) fn new(data: funnel_rrt::Plan, tree: Tree) -> Self {
        Self { data, tree }
    }

    /// Width of the rows of `field` (states or inputs) of the plan's first segment.
    fn width(&self, inputs: bool) -> usize {
        self.data
            .segments
            .first()
            .and_then(|s| if inputs { s.inputs.first() } else { s.states.first() })
            .map_or(0, Vec::len)
    }

    /// The picture of the plan with its tree and, if given, a check's kept runs.
    fn view(&self, runs: Option<&Bound<'_, PyAny>>) -> PyResult<PlanView<'_>> {
        let runs = match runs {
            Some(r) if !r.is_none() => match r.downcast::<CheckReport>() {
                Ok(r) => r.get().runs.clone(),
                Err(_) => {
                    return Err(fail(format!(
                        "runs must be a CheckReport (from Plan.check) or None, got {}",
                        args::type_name(r)
                    )))
                }
            },
            _ => Vec::new(),
        };
        let mut view = if self.data.segments.is_empty() {
            PlanView {
                plan: &self.data,
                sections: Vec::new(),
                reference: Vec::new(),
                tree: Vec::new(),
                runs: Vec::new(),
                start: None,
            }
        } else {
            PlanView::of(&self.data).map_err(plan_error)?
        };
        view.tree = self.tree.clone();
        view.runs = runs;
        Ok(view)
    }

    fn sections_of(&self) -> PyResult<Vec<(f64, Ellipse)>> {
        if self.data.segments.is_empty() {
            return Ok(Vec::new());
        }
        funnel_rrt::check::plan_sections(&self.data).map_err(plan_error)
    }
}

#[pymethods]
impl Plan {
    /// Reads a plan file, checking its format and structure (indices, lengths, joints, finite
    /// numbers); whether the plan is *safe* is `check`'s question.
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = args::path("path", path)?;
        Ok(Self::new(funnel_rrt::Plan::load(&path).map_err(plan_error)?, Vec::new()))
    }

    /// A plan from its JSON text, checked as by `load`.
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = text
            .extract()
            .map_err(|_| fail(format!("Plan.from_json needs the JSON text (a str), got {}", args::type_name(text))))?;
        Ok(Self::new(funnel_rrt::Plan::from_json(&text).map_err(plan_error)?, Vec::new()))
    }

    /// The JSON text of the plan file (deterministic: the same plan gives the same text).
    fn to_json(&self) -> String {
        self.data.to_json()
    }

    /// Writes the plan file, atomically: on any failure an existing file is left intact.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = args::path("path", path)?;
        self.data.save(&path).map_err(plan_error)
    }

    /// The system's name.
    #[getter]
    fn system(&self) -> String {
        self.data.system.clone()
    }

    /// The scene the plan was made in.
    #[getter]
    fn scene(&self) -> Scene {
        Scene(self.data.scene.clone())
    }

    /// Every generator the plan may use; `segments[k]["generator"]` indexes this list.
    #[getter]
    fn generators(&self) -> PyResult<Vec<FunnelGenerator>> {
        self.data.generators.iter().cloned().map(FunnelGenerator::wrap).collect()
    }

    /// Plan duration, seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.data.duration
    }

    /// True only if every generator of the plan is certified (a plan made with
    /// `allow_uncertified=True` and an uncertified generator is not).
    #[getter]
    fn certified(&self) -> bool {
        self.data.generators.iter().all(|g| g.certificate.is_certified())
    }

    /// Plan time of every reference sample, `(N,)`, increasing: every sample of every segment in
    /// time order, a joint between two segments once (as the first sample of the later one).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, samples(&self.data).iter().map(|s| s.0).collect())
    }

    /// The reference state at every sample, `(N, n)`, in the system's reference-state order.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (s, n) = (samples(&self.data), self.width(false));
        let v = s
            .iter()
            .flat_map(|&(_, k, j)| match self.data.segments[k].states.get(j) {
                Some(x) if x.len() == n => x.clone(),
                _ => vec![f64::NAN; n],
            })
            .collect();
        mat2(py, s.len(), n, v)
    }

    /// The reference position at every sample, `(N, 2)`: the states of the system's frame that
    /// are the workspace position (`px, py` of a robot whose states come in any order).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let [i, j] =
            if self.data.generators.is_empty() { [0, 1] } else { self.data.position_states().map_err(plan_error)? };
        let s = samples(&self.data);
        let v = s
            .iter()
            .flat_map(|&(_, k, q)| match self.data.segments[k].states.get(q) {
                Some(x) if x.len() > i.max(j) => vec![x[i], x[j]],
                _ => vec![f64::NAN; 2],
            })
            .collect();
        Ok(mat2(py, s.len(), 2, v))
    }

    /// The reference input held from every sample to the next, `(N, m)`; the plan's last
    /// sample, which no step follows, repeats the last input.
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (s, m) = (samples(&self.data), self.width(true));
        let v = s
            .iter()
            .flat_map(|&(_, k, j)| {
                let seg = &self.data.segments[k];
                match seg.inputs.get(j).or(seg.inputs.last()) {
                    Some(u) if u.len() == m => u.clone(),
                    _ => vec![f64::NAN; m],
                }
            })
            .collect();
        mat2(py, s.len(), m, v)
    }

    /// The segment of every sample, `(N,)` int64 (indices into `segments`).
    #[getter]
    fn segment_of_sample<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        samples(&self.data).iter().map(|s| s.1 as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    /// The segments in time order, each a dict: `generator` (index into `generators`),
    /// `generator_name`, `t_start`, `t_end`, `dt` (the step) and `steps`.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for s in &self.data.segments {
            let d = PyDict::new(py);
            d.set_item("generator", s.generator)?;
            d.set_item("generator_name", self.data.generators.get(s.generator).map(|g| g.name.clone()))?;
            d.set_item("t_start", s.t0)?;
            d.set_item("t_end", s.t_end())?;
            d.set_item("dt", s.dt)?;
            d.set_item("steps", s.steps())?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// How the plan was found: `seed`, `planning_ms`, `nodes`, `collision_checks`,
    /// `iterations`, `duration_before_shortcut`, `planner`.
    #[getter]
    fn stats(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &serde_json::to_value(&self.data.stats).map_err(err)?)
    }

    /// The planner's tree: each edge a `(k, 2)` array of positions. Empty unless the plan was
    /// made with `record_tree=True` (a plan read from a file has no tree).
    #[getter]
    fn tree<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.tree.iter().map(|l| mat2(py, l.len(), 2, l.iter().flatten().copied().collect())).collect()
    }

    /// The funnel's position cross-section at every reference sample: `(times (K,), centres
    /// (K, 2), shapes (K, 2, 2))`, the ellipses `{c + y : yᵀ shape⁻¹ y ≤ 1}` in world
    /// coordinates.
    fn sections<'py>(&self, py: Python<'py>) -> PyResult<Sections<'py>> {
        let s = self.sections_of()?;
        let k = s.len();
        let times = vec1(py, s.iter().map(|(t, _)| *t).collect());
        let centres = mat2(py, k, 2, s.iter().flat_map(|(_, e)| e.center()).collect());
        let shapes = arr3(py, k, 2, 2, s.iter().flat_map(|(_, e)| e.shape().into_iter().flatten()).collect());
        Ok((times, centres, shapes))
    }

    /// Re-checks the plan as `funnel check-plan` does (docs/GUIDE.md §5): from its data alone,
    /// the reference, admissibility, the funnel against the scene, switching, the goal and the
    /// start; then `trials` closed-loop runs of the true system (seeded by `seed`), keeping the
    /// positions of `keep_runs` of them for pictures. Runs without holding the GIL; Ctrl-C stops
    /// it before the next run and raises `KeyboardInterrupt`. A plan whose data cannot be
    /// checked at all (another system's generators, a run too long) is a `FunnelError`.
    #[pyo3(signature = (trials = None, seed = None, keep_runs = None), text_signature = "($self, trials=200, seed=1, keep_runs=40)")]
    fn check(
        &self,
        py: Python<'_>,
        trials: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        keep_runs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<CheckReport> {
        let cancel = CancelFlag::new();
        let opts = CheckOptions {
            trials: args::or_default("trials", trials, 200, args::uint)?,
            seed: args::or_default("seed", seed, 1, args::uint)?,
            keep_runs: args::or_default("keep_runs", keep_runs, 40, args::size)?,
            cancel: Some(cancel.clone()),
            proof_check: Some(crate::generator::proof_check),
            ..CheckOptions::default()
        };
        let r = interruptible(py, &cancel, || check_plan(&self.data, &opts))?.map_err(plan_error)?;
        Ok(CheckReport::new(r))
    }

    /// Writes an SVG picture: the obstacles, the goal, the tree (faint, if recorded), the funnel
    /// cross-sections along the reference, the reference, and the kept runs of `runs` (a
    /// `CheckReport`) if given. Written atomically.
    #[pyo3(signature = (path, runs = None))]
    fn to_svg(&self, path: &Bound<'_, PyAny>, runs: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let path = args::path("path", path)?;
        svg::write_svg(&self.view(runs)?, &path).map_err(err)
    }

    /// The SVG picture of `to_svg` as text.
    #[pyo3(signature = (runs = None))]
    fn svg(&self, runs: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        Ok(svg::plan_svg(&self.view(runs)?))
    }

    /// Writes an MCAP log for Foxglove: topics `/scene/obstacles`, `/plan/reference`,
    /// `/plan/funnel` (one `foxglove.SceneUpdate` per sample), `/plan/runs` (the kept runs of
    /// `runs`, a `CheckReport`, if given) and the JSON channel `/plan/stats`. Written atomically.
    #[pyo3(signature = (path, runs = None))]
    fn to_mcap(&self, path: &Bound<'_, PyAny>, runs: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let path = args::path("path", path)?;
        write_mcap(&self.view(runs)?, &path).map_err(err)
    }

    /// Pickling: rebuilt from the JSON text and the tree.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String, Tree))> {
        let ctor = slf.py().get_type::<Plan>().getattr("_from_parts")?.unbind();
        let p = slf.get();
        Ok((ctor, (p.data.to_json(), p.tree.clone())))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _from_parts(text: &str, tree: Tree) -> PyResult<Self> {
        Ok(Self::new(funnel_rrt::Plan::from_json(text).map_err(plan_error)?, tree))
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(system={:?}, duration={:.3}, segments={}, generators={}, certified={}, seed={})",
            self.data.system,
            self.data.duration,
            self.data.segments.len(),
            self.data.generators.len(),
            if self.certified() { "True" } else { "False" },
            self.data.stats.seed
        )
    }
}
