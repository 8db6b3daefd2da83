//! `funnelgen.Scene`: the scene file (docs/GUIDE.md §5) in memory, validated on every
//! construction.

use crate::args;
use crate::arrays::vec1;
use crate::error::{err, fail, scene_error, scene_error_with};
use funnel_rrt::SceneError;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};

/// A planning scene: the workspace box `[xmin, ymin, xmax, ymax]`, obstacles (boxes, convex
/// counter-clockwise polygons, discs, each optionally present only during a `time_window`),
/// the true start state (in the system's state order), the goal region of the position and,
/// for the waypoint planner, the waypoints.
/// Every way of making one validates it: a malformed scene is a `FunnelError` saying what is
/// wrong.
#[pyclass(module = "funnelgen", name = "Scene", frozen)]
pub(crate) struct Scene(pub(crate) funnel_rrt::Scene);

impl Scene {
    fn checked(s: funnel_rrt::Scene) -> PyResult<Self> {
        s.validate().map_err(scene_error)?;
        Ok(Self(s))
    }

    fn value(&self) -> PyResult<serde_json::Value> {
        serde_json::to_value(&self.0).map_err(err)
    }
}

#[pymethods]
impl Scene {
    /// Reads a scene file (JSON).
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = args::path("path", path)?;
        let text = std::fs::read_to_string(&path)
            .map_err(|e| fail(format!("cannot read the scene file {}: {e}", path.display())))?;
        funnel_rrt::Scene::from_json(&text)
            .map(Self)
            .map_err(|e| scene_error_with(&e, format!("{}: {e}", path.display())))
    }

    /// A scene from its JSON text.
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = text
            .extract()
            .map_err(|_| fail(format!("Scene.from_json needs the JSON text (a str), got {}", args::type_name(text))))?;
        funnel_rrt::Scene::from_json(&text).map(Self).map_err(scene_error)
    }

    /// A scene from a dict shaped like the JSON file (numbers may be numpy arrays and
    /// scalars): `{"workspace": [...], "obstacles": [...], "start": [...], "goal": {...}}`,
    /// optionally with `"waypoints": [...]`.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if d.is_none() {
            return Err(fail("Scene.from_dict: the scene is None; it needs a dict"));
        }
        let Ok(mapping) = d.downcast::<PyMapping>() else {
            return Err(fail(format!("Scene.from_dict needs a dict, got {}", args::type_name(d))));
        };
        // A plain dict for `json.dumps`, whatever the mapping's type.
        let plain = PyDict::new(d.py());
        for item in mapping.items()?.iter() {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
            plain.set_item(k, v)?;
        }
        let value = crate::json::from_python("Scene.from_dict", plain.as_any())?;
        let scene: funnel_rrt::Scene =
            serde_json::from_value(value).map_err(|e| scene_error(SceneError::Parse(e.to_string())))?;
        Self::checked(scene)
    }

    /// The JSON text of the scene file (pretty-printed, deterministic).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.0).map_err(err)
    }

    /// The scene as a dict shaped like the JSON file.
    fn to_dict(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &self.value()?)
    }

    /// Writes the scene file, atomically: on any failure an existing file is left intact.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = args::path("path", path)?;
        funnel_core::atomic::write_atomic(&path, self.to_json()?.as_bytes()).map_err(err)
    }

    /// The workspace box `[xmin, ymin, xmax, ymax]`, shape `(4,)`.
    #[getter]
    fn workspace<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.0.workspace.to_vec())
    }

    /// The plane the obstacles and the goal live in: `None` for the position plane (x, y), or
    /// the pair of coordinate names of the file's `coords` field, e.g. `("t", "theta")` (time and
    /// a state, for trajectory optimisation; the RRT and `Plan.check` refuse such scenes).
    #[getter]
    fn coords(&self) -> Option<(String, String)> {
        self.0.coords.as_ref().map(|[a, b]| (a.clone(), b.clone()))
    }

    /// The true start state, in the system's state order, shape `(n,)`.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.0.start.clone())
    }

    /// The goal region, as in the file: `{"box": [...]}`, `{"polygon": [...]}` or
    /// `{"disc": {"center": [...], "radius": r}}`.
    #[getter]
    fn goal(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &serde_json::to_value(&self.0.goal).map_err(err)?)
    }

    /// The obstacles, as in the file: a list of dicts, each one shape (`box`, `polygon` or
    /// `disc`) and optionally a `time_window` `[t_start, t_end]`.
    #[getter]
    fn obstacles(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &serde_json::to_value(&self.0.obstacles).map_err(err)?)
    }

    /// The waypoints of the waypoint planner (`plan_waypoints`), as in the file: reference
    /// states the plan passes through in order after the start, each `[x, y]`, `[x, y, θ]` or
    /// `[x, y, θ, v]`; empty when the scene has none.
    #[getter]
    fn waypoints(&self) -> Vec<Vec<f64>> {
        self.0.waypoints.clone()
    }

    /// Pickling: rebuilt from the JSON text.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String,))> {
        let ctor = slf.py().get_type::<Scene>().getattr("from_json")?.unbind();
        Ok((ctor, (slf.get().to_json()?,)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(workspace={:?}, obstacles={}, start={:?}, goal={})",
            self.0.workspace,
            self.0.obstacles.len(),
            self.0.start,
            serde_json::to_string(&self.0.goal).unwrap_or_default()
        )
    }
}
