//! The planning API's own arguments: the scene, the generators, the seeds and the planner's
//! options (the generic readers are in [`crate::args`]).

use super::scene::Scene;
use crate::args::{boolean, float, size, type_name, uint};
use crate::error::fail;
use crate::generator::FunnelGenerator;
use funnel_core::FunnelGenerator as CoreGenerator;
use funnel_rrt::{AnyScene, SceneOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The scene argument of `plan`, `plan_many` and `Planner`: a scene of either dimension.
pub(super) fn scene(obj: &Bound<'_, PyAny>) -> PyResult<AnyScene> {
    if obj.is_none() {
        return Err(fail("scene is None; it needs a funnelgen.Scene (Scene.load, Scene.from_json, Scene.from_dict)"));
    }
    match obj.downcast::<Scene>() {
        Ok(s) => Ok(s.get().0.clone()),
        Err(_) => Err(fail(format!(
            "scene must be a funnelgen.Scene (Scene.load, Scene.from_json, Scene.from_dict), got {}",
            type_name(obj)
        ))),
    }
}

/// The scene argument of a planner that plans in the plane only (`function`: `optimize`,
/// `plan_waypoints`): a 3D scene is refused naming the planner that takes it.
pub(super) fn planar_scene(function: &str, obj: &Bound<'_, PyAny>) -> PyResult<funnel_rrt::Scene> {
    match scene(obj)? {
        AnyScene::Planar(s) => Ok(s),
        AnyScene::Spatial(_) => Err(fail(format!(
            "{function} plans in the plane; this scene is in space (its workspace has 6 numbers): \
             plan it with funnelgen.plan, the funnel-tree RRT in space"
        ))),
    }
}

/// The generators argument: one `FunnelGenerator` or a non-empty sequence of them.
pub(super) fn generators(obj: &Bound<'_, PyAny>) -> PyResult<Vec<CoreGenerator>> {
    const NEED: &str = "a FunnelGenerator or a sequence of them";
    if obj.is_none() {
        return Err(fail(format!("generators is None; it needs {NEED}")));
    }
    if let Ok(g) = obj.downcast::<FunnelGenerator>() {
        return Ok(vec![g.get().data.clone()]);
    }
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Err(fail(format!(
            "generators must be {NEED}, got {} (read a generator file with FunnelGenerator.load)",
            type_name(obj)
        )));
    }
    let items = obj.try_iter().map_err(|_| fail(format!("generators must be {NEED}, got {}", type_name(obj))))?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        match item.downcast::<FunnelGenerator>() {
            Ok(g) => out.push(g.get().data.clone()),
            Err(_) => return Err(fail(format!("generators[{i}] must be a FunnelGenerator, got {}", type_name(&item)))),
        }
    }
    if out.is_empty() {
        return Err(fail("generators is empty; a plan needs at least one FunnelGenerator"));
    }
    Ok(out)
}

/// The seeds of `plan_many`: an iterable of integers ≥ 0.
pub(super) fn seeds(obj: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    if obj.is_none() {
        return Err(fail("seeds is None; it needs an iterable of integers (e.g. range(1, 11))"));
    }
    let items = obj.try_iter().map_err(|_| {
        fail(format!("seeds must be an iterable of integers (e.g. range(1, 11)), got {}", type_name(obj)))
    })?;
    items.enumerate().map(|(i, s)| uint(&format!("seeds[{i}]"), &s?)).collect()
}

/// The planner's options that `**options` may set, by their names in `PlannerOptions`.
pub(super) const PLANNER_OPTIONS: [&str; 8] = [
    "max_iterations",
    "goal_bias",
    "max_edge_length",
    "sample_spacing",
    "heading_weight",
    "cruise_speed",
    "switch_bias",
    "lead_bias",
];

/// What the keyword arguments of `plan`, `Planner` or `plan_many` set: the options of the
/// library's planning entry point (every planner's; each uses its own).
pub(super) struct Settings {
    /// Everything but the cancel flag.
    pub(super) scene: SceneOptions,
}

/// Reads the keyword arguments of `function`: its own `named` ones (among `seed`,
/// `time_limit`, `shortcut`, `allow_uncertified`, `record_tree`, and for scenes other
/// planners take, `dt`, `steps`, `sequence`) and the RRT's options. A value of `None` leaves an
/// option at its default; an unknown name is refused with the known ones listed. Ranges are
/// the planners' to check.
pub(super) fn settings(function: &str, named: &[&str], kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Settings> {
    let mut s = Settings { scene: SceneOptions::default() };
    let Some(kwargs) = kwargs else { return Ok(s) };
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        if !named.contains(&key.as_str()) && !PLANNER_OPTIONS.contains(&key.as_str()) {
            let known: Vec<&str> = named.iter().chain(PLANNER_OPTIONS.iter()).copied().collect();
            let hint = match key.as_str() {
                "seed" => " (plan_many takes its seeds as the third argument)",
                "record_tree" => " (plan records the tree; plan_many does not)",
                _ => "",
            };
            return Err(fail(format!(
                "{function}: unknown option `{key}`{hint}; the options are {}",
                known.join(", ")
            )));
        }
        if v.is_none() {
            continue;
        }
        let what = format!("{function}: option `{key}`");
        let o = &mut s.scene;
        let p = &mut o.rrt;
        match key.as_str() {
            "seed" => p.seed = uint(&what, &v)?,
            "time_limit" => p.time_limit = float(&what, &v)?,
            "shortcut" => p.shortcut = boolean(&what, &v)?,
            "record_tree" => p.record_tree = boolean(&what, &v)?,
            "allow_uncertified" => o.allow_uncertified = boolean(&what, &v)?,
            "dt" => {
                let dt = float(&what, &v)?;
                o.trajopt.dt = dt;
                o.waypoints.max_dt = dt;
            }
            "steps" => o.trajopt.steps = Some(size(&what, &v)?),
            "sequence" => o.sequence = Some(indices(&what, &v)?),
            "max_iterations" => p.max_iterations = size(&what, &v)?,
            "goal_bias" => p.goal_bias = float(&what, &v)?,
            "max_edge_length" => p.max_edge_length = float(&what, &v)?,
            "sample_spacing" => p.sample_spacing = float(&what, &v)?,
            "heading_weight" => p.heading_weight = float(&what, &v)?,
            "cruise_speed" => p.cruise_speed = Some(float(&what, &v)?),
            "switch_bias" => p.switch_bias = float(&what, &v)?,
            "lead_bias" => p.lead_bias = Some(float(&what, &v)?),
            _ => return Err(fail(format!("{function}: option `{key}` is not read here"))),
        }
    }
    Ok(s)
}

/// A sequence of generator indices (`sequence=[0, 1, 0]`).
pub(super) fn indices(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Err(fail(format!("{what} must be a list of generator indices, got {}", type_name(obj))));
    }
    let items = obj
        .try_iter()
        .map_err(|_| fail(format!("{what} must be a list of generator indices, got {}", type_name(obj))))?;
    let out = items.enumerate().map(|(i, g)| size(&format!("{what}[{i}]"), &g?)).collect::<PyResult<Vec<_>>>()?;
    if out.is_empty() {
        return Err(fail(format!("{what} is empty; it needs at least one generator index")));
    }
    Ok(out)
}
