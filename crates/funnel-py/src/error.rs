//! The package's exceptions: every error of the core, the solver layer and the planner becomes
//! a `FunnelError` (a `ValueError`) carrying the same message. The planner's typed errors map
//! to subclasses by variant: a bad scene is an `InvalidScene`, a plan that cannot be read or
//! checked an `InvalidPlan`, and no plan within the limits `NoPlanFound`; each carries `kind`
//! (the variant, in snake case) and the indices the error names as attributes.

use funnel_rrt::{PlanError, PlanningError, SceneError};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::{IntoPyObjectExt, PyErr};

create_exception!(funnelgen, FunnelError, PyValueError, "An error reported by funnelgen, with the core's message.");
create_exception!(funnelgen, NoPlanFound, FunnelError, "`plan` found no plan within its limits; the message says why.");
create_exception!(
    funnelgen,
    InvalidScene,
    FunnelError,
    "A scene that is not valid. `kind` names the cause (`parse`, `shape`, `time_window`, `waypoint_form`, \
     `waypoint_blocked`, `waypoints_with_coords`, `coords`, `start`, `start_blocked`); `obstacle`, `waypoint` \
     and `position` the parts of the scene it names (None where it names none)."
);
create_exception!(
    funnelgen,
    InvalidPlan,
    FunnelError,
    "A plan that cannot be read, checked or drawn. `kind` names the cause (`io`, `parse`, `format`, \
     `inconsistent`, `scene`, `no_generator`, `generator`, `mixed_systems`, `metadata`, `evaluation`, `unsupported`, \
     `options`, `too_much_work`, `interrupted`, `worker_panicked`); `segment`, `generator` and `path` what it \
     names (None where it names none)."
);

/// Any error of ours, as a `FunnelError` with its message.
pub(crate) fn err(e: impl std::fmt::Display) -> PyErr {
    FunnelError::new_err(e.to_string())
}

/// A `FunnelError` with a message written here.
pub(crate) fn fail(msg: impl Into<String>) -> PyErr {
    FunnelError::new_err(msg.into())
}

/// Sets the attributes of an exception (best effort: an exception without them is still the
/// right exception with the right message).
fn with_attributes(e: PyErr, attributes: &[(&str, Option<PyObject>)]) -> PyErr {
    Python::with_gil(|py| {
        let value = e.value(py);
        for (name, v) in attributes {
            let _ = value.setattr(*name, v.as_ref().map(|v| v.clone_ref(py)).unwrap_or_else(|| py.None()));
        }
    });
    e
}

fn object<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> Option<PyObject> {
    v.into_py_any(py).ok()
}

/// A scene error as an `InvalidScene` (`message` the text to raise, e.g. with the file's name).
pub(crate) fn scene_error_with(e: &SceneError, message: String) -> PyErr {
    let (kind, obstacle, waypoint, position): (&str, Option<usize>, Option<usize>, Option<&Vec<f64>>) = match e {
        SceneError::Parse(_) => ("parse", None, None, None),
        SceneError::Shape { what, .. } => {
            ("shape", what.strip_prefix("obstacle ").and_then(|i| i.parse().ok()), None, None)
        }
        SceneError::TimeWindow { obstacle, .. } => ("time_window", Some(*obstacle), None, None),
        SceneError::WaypointForm { index, .. } => ("waypoint_form", None, Some(*index), None),
        SceneError::WaypointBlocked { index, position, obstacle } => {
            ("waypoint_blocked", *obstacle, Some(*index), Some(position))
        }
        SceneError::WaypointsWithCoords => ("waypoints_with_coords", None, None, None),
        SceneError::Coords { .. } => ("coords", None, None, None),
        SceneError::Start { .. } => ("start", None, None, None),
        SceneError::StartBlocked { position, obstacle, .. } => ("start_blocked", *obstacle, None, Some(position)),
    };
    let attributes = Python::with_gil(|py| {
        vec![
            ("kind", object(py, kind)),
            ("obstacle", obstacle.and_then(|i| object(py, i))),
            ("waypoint", waypoint.and_then(|i| object(py, i))),
            ("position", position.and_then(|p| object(py, p.clone()))),
        ]
    });
    with_attributes(InvalidScene::new_err(message), &attributes)
}

/// A scene error as an `InvalidScene` with its own message.
pub(crate) fn scene_error(e: SceneError) -> PyErr {
    let message = e.to_string();
    scene_error_with(&e, message)
}

/// A plan error as an `InvalidPlan` (a plan's scene error as an `InvalidScene`, Ctrl-C as
/// `KeyboardInterrupt`).
pub(crate) fn plan_error(e: PlanError) -> PyErr {
    let message = e.to_string();
    let (kind, segment, generator, path) = match &e {
        PlanError::Io { path, .. } => ("io", None, None, Some(path.display().to_string())),
        PlanError::InFile { path, error } => {
            let inner = plan_error((**error).clone());
            return Python::with_gil(|py| {
                let _ = inner.value(py).setattr("path", path.display().to_string());
                let _ = inner.value(py).setattr("args", (message,));
                inner
            });
        }
        PlanError::Parse(_) => ("parse", None, None, None),
        PlanError::Format { .. } => ("format", None, None, None),
        PlanError::Inconsistent { segment, .. } => ("inconsistent", *segment, None, None),
        PlanError::Scene(s) => return scene_error_with(s, message),
        PlanError::NoGenerator => ("no_generator", None, None, None),
        PlanError::Generator { index, .. } => ("generator", None, Some(*index), None),
        PlanError::MixedSystems { index, .. } => ("mixed_systems", None, Some(*index), None),
        PlanError::Metadata { .. } => ("metadata", None, None, None),
        PlanError::Evaluation(_) => ("evaluation", None, None, None),
        PlanError::Unsupported(_) => ("unsupported", None, None, None),
        PlanError::Options(_) => ("options", None, None, None),
        PlanError::TooMuchWork(_) => ("too_much_work", None, None, None),
        PlanError::Interrupted => return pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
        PlanError::WorkerPanicked => ("worker_panicked", None, None, None),
    };
    let attributes = Python::with_gil(|py| {
        vec![
            ("kind", object(py, kind)),
            ("segment", segment.and_then(|i| object(py, i))),
            ("generator", generator.and_then(|i| object(py, i))),
            ("path", path.and_then(|p| object(py, p))),
        ]
    });
    with_attributes(InvalidPlan::new_err(message), &attributes)
}

/// A refusal of the planning problem or of an option, worded for Python: a bad scene is an
/// `InvalidScene`, no plan `NoPlanFound`, anything else a `FunnelError`.
pub(crate) fn planning_error(e: PlanningError) -> PyErr {
    match e {
        PlanningError::Scene(s) => scene_error(s),
        PlanningError::NotFound(why) => NoPlanFound::new_err(format!("no plan: {why}")),
        e => fail(e.to_string().replace("pass --allow-uncertified", "pass allow_uncertified=True")),
    }
}
