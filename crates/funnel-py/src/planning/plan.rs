//! `funnelgen.Plan`: a plan file (`funnelgen.plan/1`) of either dimension in memory, its
//! reference as numpy arrays, its funnel cross-sections, its re-check (`funnel check-plan`) and
//! its pictures.
//!
//! A plan in space reads, writes and gives its arrays and cross-sections as a plan in the plane
//! does; its re-check and its pictures wait for the library's: each is one function here
//! ([`check_in_space`], [`svg_in_space`], [`mcap_in_space`]) that says so, to be wired to
//! the library's with a one-line change.

use super::check::{CheckReport, Run};
use super::scene::Scene;
use crate::args;
use crate::arrays::{arr3, mat2, vec1};
use crate::error::{err, fail, plan_error};
use crate::generator::FunnelGenerator;
use crate::interrupt::interruptible;
use funnel_core::CancelFlag;
use funnel_rrt::export::{mcap::write_mcap, svg, PlanView};
use funnel_rrt::plan::{AnyPlan, PlanScene, SpatialPlan};
use funnel_rrt::section3::{position_space, SpatialSection};
use funnel_rrt::{check_plan, AnyScene, CheckOptions, Ellipse, Ellipsoid, PlanError};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::Path;

/// The edges of the planner's tree as polylines of positions (in space, their top view).
pub(super) type Tree = Vec<Vec<[f64; 2]>>;

/// `$body` with `$p` bound to the plan of either dimension: the fields and the generic methods
/// of `funnel_rrt::Plan<S>` are the same in both, so one body serves both arms.
macro_rules! each {
    ($plan:expr, $p:ident => $body:expr) => {
        match $plan {
            AnyPlan::Planar($p) => $body,
            AnyPlan::Spatial($p) => $body,
        }
    };
}

/// A plan, in the plane or in space: the scene, every generator used, and the reference in
/// segments (the `funnelgen.plan/1` file of docs/GUIDE.md §5), with the planner's tree when it
/// was asked to record it. A plan is self-contained: `check` re-derives its safety from it
/// alone. `dimension` says which: positions and cross-sections have 2 or 3 coordinates.
#[pyclass(module = "funnelgen", name = "Plan", frozen)]
pub(crate) struct Plan {
    data: AnyPlan,
    /// The planner's tree (empty unless planned with `record_tree=True`).
    tree: Tree,
}

/// `Plan.sections()`: times `(K,)`, centres `(K, d)`, shapes `(K, d, d)` (`d` = 2 or 3).
type Sections<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>);

/// Every reference sample in time order as `(plan time, segment, step)`; none for a plan
/// without segments (a start already in the goal), which `Plan::samples` does not expect.
fn samples<S: PlanScene>(p: &funnel_rrt::plan::Plan<S>) -> Vec<(f64, usize, usize)> {
    if p.segments.is_empty() {
        Vec::new()
    } else {
        p.samples().collect()
    }
}

/// `Plan.check` of a plan in space, run without the GIL as the plane's.
fn check_in_space(plan: &SpatialPlan, opts: &CheckOptions) -> Result<funnel_rrt::CheckReport, PlanError> {
    funnel_rrt::check_spatial_plan(plan, opts)
}

/// `Plan.svg` and `Plan.to_svg` of a plan in space: the SVG text of a top and a side view
/// (`to_svg` writes it atomically).
fn svg_in_space(plan: &SpatialPlan) -> PyResult<String> {
    Ok(funnel_rrt::export::spatial_svg(&funnel_rrt::export::SpatialView::of_plan(plan).map_err(plan_error)?))
}

/// `Plan.to_mcap` of a plan in space: the scene, the reference, the funnel and the vehicle as
/// Foxglove `SceneUpdate`s, written atomically.
fn mcap_in_space(plan: &SpatialPlan, path: &Path) -> PyResult<()> {
    funnel_rrt::export::write_spatial_mcap(&funnel_rrt::export::SpatialView::of_plan(plan).map_err(plan_error)?, path)
        .map_err(err)
}

/// The funnel's cross-section in space at every reference sample, `(plan time, ellipsoid)`, in
/// the order of `samples` (a sample where the funnel has no ellipsoid is left out, as in the
/// plane).
fn spatial_sections(p: &SpatialPlan) -> Result<Vec<(f64, Ellipsoid)>, PlanError> {
    let system = p.system()?;
    let sections = p
        .generators
        .iter()
        .map(|g| SpatialSection::new(g, &system).map_err(|e| PlanError::Evaluation(e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(samples(p)
        .into_iter()
        .filter_map(|(t, k, j)| {
            let s = p.segments.get(k)?;
            sections.get(s.generator)?.at(s.clock0 + s.dt * j as f64, s.states.get(j)?).map(|e| (t, e))
        })
        .collect())
}

/// The kept runs of the `runs` argument of the pictures: a `CheckReport` or None.
fn runs_of(runs: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Run>> {
    match runs {
        Some(r) if !r.is_none() => match r.downcast::<CheckReport>() {
            Ok(r) => Ok(r.get().runs.clone()),
            Err(_) => {
                Err(fail(format!("runs must be a CheckReport (from Plan.check) or None, got {}", args::type_name(r))))
            }
        },
        _ => Ok(Vec::new()),
    }
}

impl Plan {
    pub(super) fn new(data: AnyPlan, tree: Tree) -> Self {
        Self { data, tree }
    }

    /// A plan in the plane (the waypoint planner's and trajectory optimisation's).
    pub(super) fn planar(data: funnel_rrt::Plan, tree: Tree) -> Self {
        Self::new(AnyPlan::Planar(data), tree)
    }

    /// Plan duration, seconds.
    pub(super) fn duration_s(&self) -> f64 {
        each!(&self.data, p => p.duration)
    }

    /// Width of the rows of `field` (states or inputs) of the plan's first segment.
    fn width(&self, inputs: bool) -> usize {
        each!(&self.data, p => p
            .segments
            .first()
            .and_then(|s| if inputs { s.inputs.first() } else { s.states.first() })
            .map_or(0, Vec::len))
    }

    /// The reference states that are the workspace position: `(x, y)` of the system's frame in
    /// the plane (the first two states for a plan without generators), `(x, y, z)` in space.
    fn position_indices(&self) -> PyResult<Vec<usize>> {
        match &self.data {
            AnyPlan::Planar(p) if p.generators.is_empty() => Ok(vec![0, 1]),
            AnyPlan::Planar(p) => Ok(p.position_states().map_err(plan_error)?.to_vec()),
            AnyPlan::Spatial(p) => {
                let system = p.system().map_err(plan_error)?;
                let space = position_space(&system).map_err(|e| plan_error(PlanError::Evaluation(e)))?;
                Ok(space.position.to_vec())
            }
        }
    }

    /// The picture of a plan in the plane with its tree and, if given, a check's kept runs.
    fn view<'a>(&'a self, plan: &'a funnel_rrt::Plan, runs: Option<&Bound<'_, PyAny>>) -> PyResult<PlanView<'a>> {
        let runs = runs_of(runs)?;
        let mut view = if plan.segments.is_empty() {
            PlanView {
                plan,
                sections: Vec::new(),
                reference: Vec::new(),
                tree: Vec::new(),
                runs: Vec::new(),
                start: None,
            }
        } else {
            PlanView::of(plan).map_err(plan_error)?
        };
        view.tree = self.tree.clone();
        view.runs = runs;
        Ok(view)
    }
}

/// The cross-sections of a plan in the plane.
fn planar_sections(p: &funnel_rrt::Plan) -> PyResult<Vec<(f64, Ellipse)>> {
    if p.segments.is_empty() {
        return Ok(Vec::new());
    }
    funnel_rrt::check::plan_sections(p).map_err(plan_error)
}

#[pymethods]
impl Plan {
    /// Reads a plan file of either dimension (its scene's workspace says which), checking its
    /// format and structure (indices, lengths, joints, finite numbers); whether the plan is
    /// *safe* is `check`'s question.
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = args::path("path", path)?;
        Ok(Self::new(AnyPlan::load(&path).map_err(plan_error)?, Vec::new()))
    }

    /// A plan from its JSON text, checked as by `load`.
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = text
            .extract()
            .map_err(|_| fail(format!("Plan.from_json needs the JSON text (a str), got {}", args::type_name(text))))?;
        Ok(Self::new(AnyPlan::from_json(&text).map_err(plan_error)?, Vec::new()))
    }

    /// The JSON text of the plan file (deterministic: the same plan gives the same text).
    fn to_json(&self) -> String {
        each!(&self.data, p => p.to_json())
    }

    /// Writes the plan file, atomically: on any failure an existing file is left intact.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = args::path("path", path)?;
        each!(&self.data, p => p.save(&path)).map_err(plan_error)
    }

    /// The system's name.
    #[getter]
    fn system(&self) -> String {
        each!(&self.data, p => p.system.clone())
    }

    /// The workspace's dimension: 2 (a plan in the plane) or 3 (in space).
    #[getter]
    fn dimension(&self) -> usize {
        self.data.dimension()
    }

    /// The scene the plan was made in.
    #[getter]
    fn scene(&self) -> Scene {
        Scene(match &self.data {
            AnyPlan::Planar(p) => AnyScene::Planar(p.scene.clone()),
            AnyPlan::Spatial(p) => AnyScene::Spatial(p.scene.clone()),
        })
    }

    /// Every generator the plan may use; `segments[k]["generator"]` indexes this list.
    #[getter]
    fn generators(&self) -> PyResult<Vec<FunnelGenerator>> {
        each!(&self.data, p => p.generators.iter().cloned().map(FunnelGenerator::wrap).collect())
    }

    /// Plan duration, seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.duration_s()
    }

    /// True only if every generator of the plan is certified (a plan made with
    /// `allow_uncertified=True` and an uncertified generator is not).
    #[getter]
    fn certified(&self) -> bool {
        each!(&self.data, p => p.generators.iter().all(|g| g.certificate.is_certified()))
    }

    /// Plan time of every reference sample, `(N,)`, increasing: every sample of every segment in
    /// time order, a joint between two segments once (as the first sample of the later one).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, each!(&self.data, p => samples(p)).iter().map(|s| s.0).collect())
    }

    /// The reference state at every sample, `(N, n)`, in the system's reference-state order.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.width(false);
        let (len, v) = each!(&self.data, p => {
            let s = samples(p);
            let v = s
                .iter()
                .flat_map(|&(_, k, j)| match p.segments[k].states.get(j) {
                    Some(x) if x.len() == n => x.clone(),
                    _ => vec![f64::NAN; n],
                })
                .collect();
            (s.len(), v)
        });
        mat2(py, len, n, v)
    }

    /// The reference position at every sample: `(N, 2)` in the plane, `(N, 3)` in space — the
    /// states of the system's frame that are the workspace position (`px, py[, pz]` of a robot
    /// whose states come in any order).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let idx = self.position_indices()?;
        let d = idx.len();
        let (len, v) = each!(&self.data, p => {
            let s = samples(p);
            let v = s
                .iter()
                .flat_map(|&(_, k, q)| match p.segments[k].states.get(q) {
                    Some(x) if idx.iter().all(|&i| i < x.len()) => idx.iter().map(|&i| x[i]).collect(),
                    _ => vec![f64::NAN; d],
                })
                .collect::<Vec<f64>>();
            (s.len(), v)
        });
        Ok(mat2(py, len, d, v))
    }

    /// The reference input held from every sample to the next, `(N, m)`; the plan's last
    /// sample, which no step follows, repeats the last input.
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.width(true);
        let (len, v) = each!(&self.data, p => {
            let s = samples(p);
            let v = s
                .iter()
                .flat_map(|&(_, k, j)| {
                    let seg = &p.segments[k];
                    match seg.inputs.get(j).or(seg.inputs.last()) {
                        Some(u) if u.len() == m => u.clone(),
                        _ => vec![f64::NAN; m],
                    }
                })
                .collect();
            (s.len(), v)
        });
        mat2(py, len, m, v)
    }

    /// The segment of every sample, `(N,)` int64 (indices into `segments`).
    #[getter]
    fn segment_of_sample<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        each!(&self.data, p => samples(p)).iter().map(|s| s.1 as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    /// The segments in time order, each a dict: `generator` (index into `generators`),
    /// `generator_name`, `t_start`, `t_end`, `dt` (the step) and `steps`.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        let (segments, generators) = each!(&self.data, p => (&p.segments, &p.generators));
        for s in segments {
            let d = PyDict::new(py);
            d.set_item("generator", s.generator)?;
            d.set_item("generator_name", generators.get(s.generator).map(|g| g.name.clone()))?;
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
        crate::json::to_python(py, &serde_json::to_value(each!(&self.data, p => &p.stats)).map_err(err)?)
    }

    /// The planner's tree: each edge a `(k, 2)` array of positions (in space, the top view:
    /// `x`, `y`). Empty unless the plan was made with `record_tree=True` (a plan read from a file
    /// has no tree).
    #[getter]
    fn tree<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.tree.iter().map(|l| mat2(py, l.len(), 2, l.iter().flatten().copied().collect())).collect()
    }

    /// The funnel's position cross-section at every reference sample: `(times (K,), centres
    /// (K, d), shapes (K, d, d))`, the ellipses (`d` = 2, in the plane) or ellipsoids (`d` = 3,
    /// in space) `{c + y : yᵀ shape⁻¹ y ≤ 1}` in world coordinates.
    fn sections<'py>(&self, py: Python<'py>) -> PyResult<Sections<'py>> {
        // (times, centres, shapes, d) flattened row by row.
        let (times, centres, shapes, d): (Vec<f64>, Vec<f64>, Vec<f64>, usize) = match &self.data {
            AnyPlan::Planar(p) => {
                let s = planar_sections(p)?;
                (
                    s.iter().map(|(t, _)| *t).collect(),
                    s.iter().flat_map(|(_, e)| e.center()).collect(),
                    s.iter().flat_map(|(_, e)| e.shape().into_iter().flatten()).collect(),
                    2,
                )
            }
            AnyPlan::Spatial(p) => {
                let s = if p.segments.is_empty() { Vec::new() } else { spatial_sections(p).map_err(plan_error)? };
                (
                    s.iter().map(|(t, _)| *t).collect(),
                    s.iter().flat_map(|(_, e)| e.center()).collect(),
                    s.iter().flat_map(|(_, e)| e.shape().into_iter().flatten()).collect(),
                    3,
                )
            }
        };
        let k = times.len();
        Ok((vec1(py, times), mat2(py, k, d, centres), arr3(py, k, d, d, shapes)))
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
        let r = match &self.data {
            AnyPlan::Planar(p) => interruptible(py, &cancel, || check_plan(p, &opts))?.map_err(plan_error)?,
            AnyPlan::Spatial(p) => interruptible(py, &cancel, || check_in_space(p, &opts))?.map_err(plan_error)?,
        };
        Ok(CheckReport::new(r))
    }

    /// Writes an SVG picture: the obstacles, the goal, the tree (faint, if recorded), the funnel
    /// cross-sections along the reference, the reference, and the kept runs of `runs` (a
    /// `CheckReport`) if given. Written atomically.
    #[pyo3(signature = (path, runs = None))]
    fn to_svg(&self, path: &Bound<'_, PyAny>, runs: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let path = args::path("path", path)?;
        match &self.data {
            AnyPlan::Planar(p) => svg::write_svg(&self.view(p, runs)?, &path).map_err(err),
            AnyPlan::Spatial(p) => {
                runs_of(runs)?;
                funnel_core::atomic::write_atomic(&path, svg_in_space(p)?.as_bytes()).map_err(err)
            }
        }
    }

    /// The SVG picture of `to_svg` as text.
    #[pyo3(signature = (runs = None))]
    fn svg(&self, runs: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        match &self.data {
            AnyPlan::Planar(p) => Ok(svg::plan_svg(&self.view(p, runs)?)),
            AnyPlan::Spatial(p) => {
                runs_of(runs)?;
                svg_in_space(p)
            }
        }
    }

    /// Writes an MCAP log for Foxglove: topics `/scene/obstacles`, `/plan/reference`,
    /// `/plan/funnel` (one `foxglove.SceneUpdate` per sample), `/plan/runs` (the kept runs of
    /// `runs`, a `CheckReport`, if given) and the JSON channel `/plan/stats`. Written atomically.
    #[pyo3(signature = (path, runs = None))]
    fn to_mcap(&self, path: &Bound<'_, PyAny>, runs: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let path = args::path("path", path)?;
        match &self.data {
            AnyPlan::Planar(p) => write_mcap(&self.view(p, runs)?, &path).map_err(err),
            AnyPlan::Spatial(p) => {
                runs_of(runs)?;
                mcap_in_space(p, &path)
            }
        }
    }

    /// Pickling: rebuilt from the JSON text and the tree.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String, Tree))> {
        let ctor = slf.py().get_type::<Plan>().getattr("_from_parts")?.unbind();
        let p = slf.get();
        Ok((ctor, (p.to_json(), p.tree.clone())))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _from_parts(text: &str, tree: Tree) -> PyResult<Self> {
        Ok(Self::new(AnyPlan::from_json(text).map_err(plan_error)?, tree))
    }

    fn __repr__(&self) -> String {
        // The plane's repr is unchanged; a plan in space says so.
        let dimension = if self.data.dimension() == 3 { ", dimension=3" } else { "" };
        each!(&self.data, p => format!(
            "Plan(system={:?}, duration={:.3}, segments={}, generators={}, certified={}, seed={}{dimension})",
            p.system,
            p.duration,
            p.segments.len(),
            p.generators.len(),
            if self.certified() { "True" } else { "False" },
            p.stats.seed
        ))
    }
}
