//! `funnelgen.Scene`: the scene file (docs/GUIDE.md §5) in memory, of either dimension (a
//! workspace of 4 numbers: the plane; 6: space), validated on every construction.

use crate::args;
use crate::arrays::vec1;
use crate::error::{err, fail, scene_error, scene_error_with};
use funnel_rrt::{AnyScene, SceneError, SpatialScene};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};

/// A planning scene, in the plane or in space. In the plane: the workspace box
/// `[xmin, ymin, xmax, ymax]`, obstacles (boxes, convex counter-clockwise polygons, discs), the
/// goal region of the position (a box, a polygon or a disc) and, for the waypoint planner, the
/// waypoints. In space: the workspace box `[xmin, ymin, zmin, xmax, ymax, zmax]`, obstacles
/// (boxes, spheres, vertical cylinders, convex hulls of points) and the goal (a box, a sphere or
/// a cylinder). Each obstacle is optionally present only during a `time_window`; the true start
/// state is in the system's state order, its first entries the position.
/// Every way of making one validates it: a malformed scene is a `FunnelError` saying what is
/// wrong.
#[pyclass(module = "funnelgen", name = "Scene", frozen)]
pub(crate) struct Scene(pub(crate) AnyScene);

impl Scene {
    /// A scene read from a JSON document already parsed (`from_dict`), checked as the file
    /// reader checks it. The workspace's length picks the dimension, as `AnyScene::from_json`
    /// does; the plane's path is the one `from_dict` always took.
    fn from_value(value: serde_json::Value) -> Result<Self, SceneError> {
        let parse = |e: serde_json::Error| SceneError::Parse(e.to_string());
        let n = value.get("workspace").and_then(|w| w.as_array()).map(Vec::len);
        let scene = match n {
            Some(6) => {
                let s: SpatialScene = serde_json::from_value(value).map_err(parse)?;
                s.validate()?;
                AnyScene::Spatial(s)
            }
            Some(4) | None => {
                let s: funnel_rrt::Scene = serde_json::from_value(value).map_err(parse)?;
                s.validate()?;
                AnyScene::Planar(s)
            }
            Some(n) => {
                return Err(SceneError::Parse(format!(
                    "workspace has {n} numbers: give 4 (a plane, [xmin, ymin, xmax, ymax]) or 6 (space, \
                     [xmin, ymin, zmin, xmax, ymax, zmax])"
                )))
            }
        };
        Ok(Self(scene))
    }

    fn value(&self) -> PyResult<serde_json::Value> {
        serde_json::to_value(&self.0).map_err(err)
    }

    /// The number of obstacles (for the planner's `__repr__`).
    pub(super) fn obstacle_count(scene: &AnyScene) -> usize {
        match scene {
            AnyScene::Planar(s) => s.obstacles.len(),
            AnyScene::Spatial(s) => s.obstacles.len(),
        }
    }

    /// The workspace's numbers: 4 in the plane, 6 in space.
    fn workspace_numbers(&self) -> Vec<f64> {
        match &self.0 {
            AnyScene::Planar(s) => s.workspace.to_vec(),
            AnyScene::Spatial(s) => s.workspace.to_vec(),
        }
    }

    fn start_state(&self) -> &[f64] {
        match &self.0 {
            AnyScene::Planar(s) => &s.start,
            AnyScene::Spatial(s) => &s.start,
        }
    }

    /// The goal as the file writes it.
    fn goal_value(&self) -> PyResult<serde_json::Value> {
        match &self.0 {
            AnyScene::Planar(s) => serde_json::to_value(&s.goal),
            AnyScene::Spatial(s) => serde_json::to_value(&s.goal),
        }
        .map_err(err)
    }
}

#[pymethods]
impl Scene {
    /// Reads a scene file (JSON) of either dimension: a workspace of 4 numbers is a scene in
    /// the plane, 6 numbers one in space.
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = args::path("path", path)?;
        let text = std::fs::read_to_string(&path)
            .map_err(|e| fail(format!("cannot read the scene file {}: {e}", path.display())))?;
        AnyScene::from_json(&text).map(Self).map_err(|e| scene_error_with(&e, format!("{}: {e}", path.display())))
    }

    /// A scene from its JSON text.
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = text
            .extract()
            .map_err(|_| fail(format!("Scene.from_json needs the JSON text (a str), got {}", args::type_name(text))))?;
        AnyScene::from_json(&text).map(Self).map_err(scene_error)
    }

    /// A scene from a dict shaped like the JSON file (numbers may be numpy arrays and
    /// scalars): `{"workspace": [...], "obstacles": [...], "start": [...], "goal": {...}}`,
    /// optionally with `"waypoints": [...]`; a workspace of 6 numbers makes a scene in space.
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
        Self::from_value(value).map_err(scene_error)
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

    /// The workspace box: `[xmin, ymin, xmax, ymax]`, shape `(4,)`, in the plane;
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`, shape `(6,)`, in space.
    #[getter]
    fn workspace<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.workspace_numbers())
    }

    /// The workspace's dimension: 2 (the plane) or 3 (space).
    #[getter]
    fn dimension(&self) -> usize {
        self.0.dimension()
    }

    /// The plane the obstacles and the goal live in: `None` for the position plane (x, y), or
    /// the pair of coordinate names of the file's `coords` field, e.g. `("t", "theta")` (time and
    /// a state, for trajectory optimisation; the RRT and `Plan.check` refuse such scenes).
    /// Always `None` in space (a scene in space is in positions).
    #[getter]
    fn coords(&self) -> Option<(String, String)> {
        match &self.0 {
            AnyScene::Planar(s) => s.coords.as_ref().map(|[a, b]| (a.clone(), b.clone())),
            AnyScene::Spatial(_) => None,
        }
    }

    /// The true start state, in the system's state order, shape `(n,)`.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.start_state().to_vec())
    }

    /// The goal region, as in the file: in the plane `{"box": [...]}`, `{"polygon": [...]}` or
    /// `{"disc": {"center": [...], "radius": r}}`; in space `{"box": [...]}`,
    /// `{"sphere": {"center": [...], "radius": r}}` or
    /// `{"cylinder": {"center": [x, y], "radius": r, "z": [z0, z1]}}`.
    #[getter]
    fn goal(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &self.goal_value()?)
    }

    /// The obstacles, as in the file: a list of dicts, each one shape (`box`, `polygon` or
    /// `disc` in the plane; `box`, `sphere`, `cylinder` or `convex` in space) and optionally a
    /// `time_window` `[t_start, t_end]`.
    #[getter]
    fn obstacles(&self, py: Python<'_>) -> PyResult<PyObject> {
        let value = match &self.0 {
            AnyScene::Planar(s) => serde_json::to_value(&s.obstacles),
            AnyScene::Spatial(s) => serde_json::to_value(&s.obstacles),
        };
        crate::json::to_python(py, &value.map_err(err)?)
    }

    /// The waypoints, as in the file: in the plane, reference states the waypoint planner
    /// (`plan_waypoints`) passes through in order after the start, each `[x, y]`, `[x, y, θ]` or
    /// `[x, y, θ, v]`; in space, positions `[x, y, z, ...]`. Empty when the scene has none.
    #[getter]
    fn waypoints(&self) -> Vec<Vec<f64>> {
        match &self.0 {
            AnyScene::Planar(s) => s.waypoints.clone(),
            AnyScene::Spatial(s) => s.waypoints.clone(),
        }
    }

    /// Pickling: rebuilt from the JSON text.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String,))> {
        let ctor = slf.py().get_type::<Scene>().getattr("from_json")?.unbind();
        Ok((ctor, (slf.get().to_json()?,)))
    }

    fn __repr__(&self) -> String {
        // The plane's repr is unchanged; a scene in space says so.
        let dimension = if self.0.dimension() == 3 { ", dimension=3" } else { "" };
        format!(
            "Scene(workspace={:?}, obstacles={}, start={:?}, goal={}{dimension})",
            self.workspace_numbers(),
            Self::obstacle_count(&self.0),
            self.start_state(),
            match &self.0 {
                AnyScene::Planar(s) => serde_json::to_string(&s.goal),
                AnyScene::Spatial(s) => serde_json::to_string(&s.goal),
            }
            .unwrap_or_default()
        )
    }
}
