//! Scenes (the scene file of docs/GUIDE.md §5): where a plan must stay, what it must avoid,
//! where it starts and ends. This module holds the plane's scene; [`spatial`] the 3D one
//! ([`SpatialScene`], a workspace of six numbers) and [`AnyScene`], the reader of either.
//!
//! ```json
//! {"workspace": [-5, -8, 5, 8],
//!  "obstacles": [{"box": [-1, -1, 1, 1]},
//!                {"polygon": [[2, 0], [3, 0], [2.5, 1]]},
//!                {"disc": {"center": [0, 4], "radius": 0.5}, "time_window": [1.0, 3.0]}],
//!  "start": [0, -6, 0, 1],
//!  "goal": {"box": [-0.5, 5.5, 0.5, 6.5]}}
//! ```

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub mod spatial;

pub use spatial::{AnyScene, Obstacle3, Shape3, SpatialScene, MAX_CONVEX_POINTS};

/// A scene that failed validation: one variant per cause, with the parts of the scene it names.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// Not JSON, or JSON that is not a scene (a missing, unknown or mistyped field).
    #[error("invalid scene: {0}")]
    Parse(String),
    /// A shape that is not valid; `what` names it (`workspace`, `obstacle 3`, `goal`; in a 3D
    /// scene also `waypoint 2`, a waypoint that is not `[x, y, z, …]` of finite numbers).
    #[error("invalid scene: {what}: {problem}")]
    Shape {
        /// The shape: `workspace`, `obstacle <i>`, `goal` or (3D) `waypoint <i>`.
        what: String,
        /// What is wrong with it.
        problem: String,
    },
    /// An obstacle's time window is not `[t_start, t_end]` with finite `t_start ≤ t_end`.
    #[error("invalid scene: obstacle {obstacle}: time window {window:?} is not valid")]
    TimeWindow {
        /// The obstacle's index.
        obstacle: usize,
        /// The window as written.
        window: [f64; 2],
    },
    /// A waypoint that is not `[x, y]`, `[x, y, heading]` or `[x, y, heading, speed]` of
    /// finite numbers.
    #[error("invalid scene: waypoint {index} {waypoint:?}: give [x, y], [x, y, heading] or [x, y, heading, speed], all finite and within ±1e9 (MAX_COORDINATE)")]
    WaypointForm {
        /// The waypoint's index.
        index: usize,
        /// The waypoint as written.
        waypoint: Vec<f64>,
    },
    /// A waypoint outside the workspace (`obstacle: None`) or inside a permanent obstacle.
    #[error("invalid scene: waypoint {index} at {position:?} is {}", place(*.obstacle))]
    WaypointBlocked {
        /// The waypoint's index.
        index: usize,
        /// Its position.
        position: Vec<f64>,
        /// The obstacle it lies in; `None`: it lies outside the workspace.
        obstacle: Option<usize>,
    },
    /// Waypoints in a scene whose plane is not the position plane.
    #[error("invalid scene: waypoints live in the position plane; a scene with coords cannot have them")]
    WaypointsWithCoords,
    /// `coords` that name no state of the system, time as the second axis, or one axis twice.
    #[error("invalid scene: coords {coords:?}: {problem}")]
    Coords {
        /// The scene's `coords`.
        coords: [String; 2],
        /// What is wrong with them.
        problem: String,
    },
    /// A start that is not a finite state of the right length.
    #[error("invalid scene: start {start:?} {problem}")]
    Start {
        /// The start as written.
        start: Vec<f64>,
        /// What is wrong with it.
        problem: String,
    },
    /// A start outside the workspace (`obstacle: None`) or inside an obstacle present at `t = 0`,
    /// at `position` in the scene's plane.
    #[error("invalid scene: start position {position:?}{} is {}", in_coords(.coords), place(*.obstacle))]
    StartBlocked {
        /// The start in the scene's plane.
        position: Vec<f64>,
        /// The scene's `coords`, if it has them.
        coords: Option<[String; 2]>,
        /// The obstacle it lies in; `None`: it lies outside the workspace.
        obstacle: Option<usize>,
    },
}

fn place(obstacle: Option<usize>) -> String {
    match obstacle {
        None => "outside the workspace".into(),
        Some(i) => format!("inside obstacle {i}"),
    }
}

fn in_coords(coords: &Option<[String; 2]>) -> String {
    coords.as_ref().map(|c| format!(" in coords {c:?}")).unwrap_or_default()
}

/// A planar convex shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Axis-aligned box `[xmin, ymin, xmax, ymax]`.
    Box([f64; 4]),
    /// Convex polygon, vertices counter-clockwise.
    Polygon(Vec<[f64; 2]>),
    /// Disc.
    Disc {
        /// Centre.
        center: [f64; 2],
        /// Radius (positive).
        radius: f64,
    },
}

impl Shape {
    fn validate(&self, what: &str) -> Result<(), SceneError> {
        let bad = |problem: String| Err(SceneError::Shape { what: what.to_string(), problem });
        let coordinates: Vec<f64> = match self {
            Shape::Box(b) => b.to_vec(),
            Shape::Polygon(v) => v.iter().flatten().copied().collect(),
            Shape::Disc { center, radius } => vec![center[0], center[1], *radius],
        };
        if let Some(x) = coordinates.iter().find(|x| x.abs() > MAX_COORDINATE) {
            return bad(format!("coordinate {x:e} is beyond ±{MAX_COORDINATE:e} (MAX_COORDINATE)"));
        }
        match self {
            Shape::Box(b) => {
                if b.iter().any(|x| !x.is_finite()) {
                    return bad(format!("box {b:?} has a non-finite coordinate"));
                }
                if b[0] >= b[2] || b[1] >= b[3] {
                    return bad(format!("box {b:?} is empty (need xmin < xmax and ymin < ymax)"));
                }
            }
            Shape::Polygon(v) => {
                if v.len() < 3 {
                    return bad(format!("polygon has {} vertices; at least 3 are needed", v.len()));
                }
                if v.iter().flatten().any(|x| !x.is_finite()) {
                    return bad("polygon has a non-finite coordinate".into());
                }
                // Convex and counter-clockwise: every turn is to the left ...
                let n = v.len();
                let mut turning = 0.0;
                for i in 0..n {
                    let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
                    let (d1, d2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
                    let cross = d1[0] * d2[1] - d1[1] * d2[0];
                    if cross <= 0.0 {
                        return bad(format!(
                            "polygon is not convex and counter-clockwise at vertex {} {:?}",
                            (i + 1) % n,
                            b
                        ));
                    }
                    turning += cross.atan2(d1[0] * d2[0] + d1[1] * d2[1]);
                }
                // ... and it goes round once: left turns that add up to 4π or more are a star
                // (a pentagram turns left at every vertex), whose edges cross. Each turn is in
                // (0, π), so the sum is a multiple of 2π up to rounding.
                if !turning.is_finite() || turning > 3.0 * std::f64::consts::PI {
                    return bad(format!(
                        "polygon winds {} times round its inside: its edges cross (give the vertices of a convex polygon in counter-clockwise order)",
                        (turning / std::f64::consts::TAU).round()
                    ));
                }
            }
            Shape::Disc { center, radius } => {
                if center.iter().any(|x| !x.is_finite()) || !radius.is_finite() || *radius <= 0.0 {
                    return bad(format!("disc at {center:?} with radius {radius} is not valid"));
                }
            }
        }
        Ok(())
    }

    /// True if the point lies in the (closed) shape.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match self {
            Shape::Box(b) => b[0] <= p[0] && p[0] <= b[2] && b[1] <= p[1] && p[1] <= b[3],
            Shape::Polygon(v) => (0..v.len()).all(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
            }),
            Shape::Disc { center, radius } => {
                (p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2) <= radius * radius
            }
        }
    }
}

/// An obstacle: a shape, present always or only during a time window. Read strictly
/// (`one_shape`): one shape and an optional `time_window`, nothing else.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Obstacle {
    /// The obstacle's shape.
    #[serde(flatten)]
    pub shape: Shape,
    /// `[t_start, t_end]` when the obstacle is present; always present if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_window: Option<[f64; 2]>,
}

impl<'de> Deserialize<'de> for Obstacle {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let (shape, time_window) = one_shape(deserializer, "`box`, `polygon` or `disc`")?;
        Ok(Obstacle { shape, time_window })
    }
}

/// Reads an obstacle object strictly, for scenes of either dimension: exactly one shape key
/// (one of `kinds`, which the message names) and an optional `time_window`. A second shape or
/// an unknown key is refused naming the keys — with serde's `flatten` either would be dropped
/// without a word, and the scene read would not be the scene written.
pub(crate) fn one_shape<'de, D: serde::Deserializer<'de>, S: serde::de::DeserializeOwned>(
    deserializer: D,
    kinds: &str,
) -> Result<(S, Option<[f64; 2]>), D::Error> {
    use serde::de::Error;
    let mut map = serde_json::Map::<String, serde_json::Value>::deserialize(deserializer)?;
    let time_window = match map.remove("time_window") {
        Some(w) => {
            serde_json::from_value::<Option<[f64; 2]>>(w).map_err(|e| D::Error::custom(format!("time_window: {e}")))?
        }
        None => None,
    };
    if map.len() != 1 {
        let keys: Vec<&String> = map.keys().collect();
        return Err(D::Error::custom(format!(
            "an obstacle is one shape ({kinds}) and an optional `time_window`; this one has {keys:?} besides"
        )));
    }
    let shape = serde_json::from_value(serde_json::Value::Object(map)).map_err(D::Error::custom)?;
    Ok((shape, time_window))
}

impl Obstacle {
    /// True if the obstacle is present at time `t`.
    pub fn active_at(&self, t: f64) -> bool {
        self.time_window.is_none_or(|w| w[0] <= t && t <= w[1])
    }
}

/// A planning scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Workspace bounds `[xmin, ymin, xmax, ymax]`.
    pub workspace: [f64; 4],
    /// Obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Start state (in the system's state order).
    pub start: Vec<f64>,
    /// Goal region for the position.
    pub goal: Shape,
    /// The plane the workspace, the obstacles and the goal live in: `[first, second]`, where
    /// `first` is `"t"` (plan time) or a state name and `second` a state name, e.g.
    /// `["t", "theta"]`. Absent: the position plane `(x, y)` of today's scenes (and the file
    /// reads and writes exactly as before). The names are checked against the planning system
    /// by [`Scene::resolve_coords`] when a problem is built; a scene alone cannot know them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coords: Option<[String; 2]>,
    /// Waypoints for the waypoint planner ([`crate::planner::waypoints`]): reference states the
    /// plan passes through, in order after the start, each `[x, y]`, `[x, y, θ]` or
    /// `[x, y, θ, v]` (a heading or speed left out is the planner's to choose: headings from a
    /// set of candidates, the speed the start's). The last is where the plan ends; the final
    /// funnel must lie in `goal`. Absent: the file reads and writes as before.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub waypoints: Vec<Vec<f64>>,
}

/// One axis of a scene's plane, resolved against a system's states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coord {
    /// Plan time.
    Time,
    /// The state with this index (in the system's state order).
    State(usize),
}

/// The largest magnitude of a scene coordinate (metres, seconds or state units): a million
/// kilometres is no robot's workspace, and below it every sum and square the planner forms
/// stays finite (a workspace of ±1e308 has a width of ∞).
pub const MAX_COORDINATE: f64 = 1e9;

/// The name of the time coordinate in [`Scene::coords`].
pub(crate) const TIME_COORD: &str = "t";

impl Scene {
    /// Reads and validates a scene from JSON.
    pub fn from_json(text: &str) -> Result<Self, SceneError> {
        funnel_core::json::check_unique_keys(text).map_err(SceneError::Parse)?;
        // A workspace of another length is named, not left to serde's "trailing characters".
        if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
            match value.get("workspace").and_then(|w| w.as_array()).map(Vec::len) {
                Some(4) | None => {}
                Some(6) => {
                    return Err(SceneError::Parse(
                        "this is a 3D scene (its workspace has 6 numbers) where a planar one (4 numbers) is read: \
                         the planners of this version plan in the plane (a 3D scene reads with AnyScene::from_json)"
                            .into(),
                    ))
                }
                Some(n) => {
                    return Err(SceneError::Parse(format!("workspace has {n} numbers: give 4 (a plane) or 6 (3D)")))
                }
            }
        }
        let s: Scene = serde_json::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every shape, the start (finite, inside the workspace, not in a permanent
    /// obstacle) and that the goal lies in the workspace.
    pub fn validate(&self) -> Result<(), SceneError> {
        Shape::Box(self.workspace).validate("workspace")?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.shape.validate(&format!("obstacle {i}"))?;
            if let Some(w) = o.time_window {
                if !(w[0].is_finite() && w[1].is_finite() && w[0] <= w[1]) {
                    return Err(SceneError::TimeWindow { obstacle: i, window: w });
                }
            }
        }
        self.goal.validate("goal")?;
        if !self.waypoints.is_empty() && self.coords.is_some() {
            return Err(SceneError::WaypointsWithCoords);
        }
        for (i, w) in self.waypoints.iter().enumerate() {
            if !(2..=4).contains(&w.len()) || w.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
                return Err(SceneError::WaypointForm { index: i, waypoint: w.clone() });
            }
            let p = [w[0], w[1]];
            if !Shape::Box(self.workspace).contains(p) {
                return Err(SceneError::WaypointBlocked { index: i, position: p.to_vec(), obstacle: None });
            }
            if let Some(j) = self.obstacles.iter().position(|o| o.time_window.is_none() && o.shape.contains(p)) {
                return Err(SceneError::WaypointBlocked { index: i, position: p.to_vec(), obstacle: Some(j) });
            }
        }
        if let Some([a, b]) = &self.coords {
            if b == TIME_COORD {
                return Err(SceneError::Coords {
                    coords: [a.clone(), b.clone()],
                    problem: "time can only be the first coordinate (the horizontal axis)".into(),
                });
            }
            if a == b {
                return Err(SceneError::Coords {
                    coords: [a.clone(), b.clone()],
                    problem: "both axes name the same coordinate".into(),
                });
            }
            // Where the start lies in the scene's plane depends on the system's state order,
            // which only [`Scene::resolve_coords`] knows: it checks the start there.
            if self.start.is_empty() || self.start.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
                return Err(SceneError::Start {
                    start: self.start.clone(),
                    problem: format!("is not a finite state within ±{MAX_COORDINATE:e}"),
                });
            }
            return Ok(());
        }
        if self.start.len() < 2 || self.start.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
            return Err(SceneError::Start {
                start: self.start.clone(),
                problem: format!("needs at least a finite position, every entry within ±{MAX_COORDINATE:e}"),
            });
        }
        let p = [self.start[0], self.start[1]];
        if !Shape::Box(self.workspace).contains(p) {
            return Err(SceneError::StartBlocked { position: p.to_vec(), coords: None, obstacle: None });
        }
        if let Some(i) = self.obstacles.iter().position(|o| o.active_at(0.0) && o.shape.contains(p)) {
            return Err(SceneError::StartBlocked { position: p.to_vec(), coords: None, obstacle: Some(i) });
        }
        Ok(())
    }

    /// The scene's two coordinates resolved against a system's state names: for a scene
    /// without `coords`, `None` (the position plane, whatever the planner makes of it). Fails
    /// naming the unknown coordinate and the system's states, or if the start (at `t = 0`)
    /// lies outside the workspace or inside an obstacle of the plane.
    pub fn resolve_coords(&self, states: &[String]) -> Result<Option<[Coord; 2]>, SceneError> {
        let Some(names) = &self.coords else { return Ok(None) };
        let resolve = |name: &str, time_ok: bool| -> Result<Coord, SceneError> {
            if time_ok && name == TIME_COORD {
                return Ok(Coord::Time);
            }
            states.iter().position(|s| s == name).map(Coord::State).ok_or_else(|| SceneError::Coords {
                coords: names.clone(),
                problem: format!(
                    "`{name}` is not {}one of the system's states {states:?}",
                    if time_ok { "`t` or " } else { "" }
                ),
            })
        };
        let coords = [resolve(&names[0], true)?, resolve(&names[1], false)?];
        if self.start.len() != states.len() {
            return Err(SceneError::Start {
                start: self.start.clone(),
                problem: format!(
                    "has {} entries; the system has the {} states {states:?}",
                    self.start.len(),
                    states.len()
                ),
            });
        }
        let p = self.point(coords, 0.0, &self.start);
        if !Shape::Box(self.workspace).contains(p) {
            return Err(SceneError::StartBlocked { position: p.to_vec(), coords: Some(names.clone()), obstacle: None });
        }
        if let Some(i) = self.obstacles.iter().position(|o| o.active_at(0.0) && o.shape.contains(p)) {
            return Err(SceneError::StartBlocked {
                position: p.to_vec(),
                coords: Some(names.clone()),
                obstacle: Some(i),
            });
        }
        Ok(Some(coords))
    }

    /// The point of the scene's plane of state `x` at time `t` under resolved `coords`.
    pub fn point(&self, coords: [Coord; 2], t: f64, x: &[f64]) -> [f64; 2] {
        let at = |c: Coord| match c {
            Coord::Time => t,
            Coord::State(i) => x[i],
        };
        [at(coords[0]), at(coords[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"{"workspace": [-5, -8, 5, 8],
        "obstacles": [{"box": [-1, -1, 1, 1]},
                      {"polygon": [[2, 0], [3, 0], [2.5, 1]]},
                      {"disc": {"center": [0, 4], "radius": 0.5}, "time_window": [1.0, 3.0]}],
        "start": [0, -6, 0, 1],
        "goal": {"box": [-0.5, 5.5, 0.5, 6.5]}}"#;

    #[test]
    fn scene_round_trips_and_answers_queries() {
        let s = Scene::from_json(SCENE).unwrap();
        assert_eq!(s.obstacles.len(), 3);
        assert!(s.obstacles[1].shape.contains([2.5, 0.5]));
        assert!(!s.obstacles[1].shape.contains([2.1, 0.9]));
        assert!(!s.obstacles[2].active_at(0.5) && s.obstacles[2].active_at(2.0));
        let back = Scene::from_json(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn bad_scenes_name_the_problem() {
        let cases = [
            (SCENE.replace("[0, -6, 0, 1]", "[0, 0, 0, 1]"), "inside obstacle 0"),
            (SCENE.replace("[0, -6, 0, 1]", "[9, 0, 0, 1]"), "outside the workspace"),
            (SCENE.replace("[-1, -1, 1, 1]", "[1, -1, -1, 1]"), "obstacle 0"),
            (SCENE.replace("[[2, 0], [3, 0], [2.5, 1]]", "[[2, 0], [2.5, 1], [3, 0]]"), "convex"),
            (SCENE.replace("\"radius\": 0.5", "\"radius\": -1"), "obstacle 2"),
            (SCENE.replace("\"start\"", "\"begin\""), "unknown field"),
            (SCENE.replace("[-5, -8, 5, 8]", "[-1e308, -8, 1e308, 8]"), "workspace: coordinate -1e308 is beyond ±1e9"),
            (SCENE.replace("[0, -6, 0, 1]", "[0, -6, 0, 1e300]"), "within ±1e9"),
            // A pentagram turns left at every vertex but its edges cross.
            (
                SCENE.replace(
                    "[[2, 0], [3, 0], [2.5, 1]]",
                    "[[4, 3], [2.191, 3.588], [3.309, 2.049], [3.309, 3.951], [2.191, 2.412]]",
                ),
                "winds 2 times",
            ),
        ];
        // An obstacle is one shape: a second one, or a key no obstacle has, is named.
        let strict = [
            (
                SCENE.replace(
                    r#"{"box": [-1, -1, 1, 1]}"#,
                    r#"{"box": [-1, -1, 1, 1], "disc": {"center": [0, 0], "radius": 1}}"#,
                ),
                r#"has ["box", "disc"] besides"#,
            ),
            (SCENE.replace(r#"{"box": [-1, -1, 1, 1]}"#, r#"{"box": [-1, -1, 1, 1], "colour": "red"}"#), "\"colour\""),
            (SCENE.replace(r#"{"box": [-1, -1, 1, 1]}"#, r#"{"time_window": [0, 1]}"#), "has [] besides"),
        ];
        for (text, why) in cases.into_iter().chain(strict) {
            let e = Scene::from_json(&text).unwrap_err().to_string();
            assert!(e.contains(why), "{why}: {e}");
        }
    }

    #[test]
    fn bad_scenes_are_typed_with_the_parts_they_name() {
        let err = |text: String| Scene::from_json(&text).unwrap_err();
        assert_eq!(
            err(SCENE.replace("[0, -6, 0, 1]", "[0, 0, 0, 1]")),
            SceneError::StartBlocked { position: vec![0.0, 0.0], coords: None, obstacle: Some(0) }
        );
        assert_eq!(
            err(SCENE.replace("[0, -6, 0, 1]", "[9, 0, 0, 1]")),
            SceneError::StartBlocked { position: vec![9.0, 0.0], coords: None, obstacle: None }
        );
        assert!(matches!(
            err(SCENE.replace("\"radius\": 0.5", "\"radius\": -1")),
            SceneError::Shape { what, .. } if what == "obstacle 2"
        ));
        assert_eq!(
            err(SCENE.replace("[1.0, 3.0]", "[3.0, 1.0]")),
            SceneError::TimeWindow { obstacle: 2, window: [3.0, 1.0] }
        );
        assert!(matches!(err(SCENE.replace("\"start\"", "\"begin\"")), SceneError::Parse(_)));
        // A workspace of the wrong length is named; a 3D scene is told apart.
        let three =
            r#"{"workspace": [0, 0, 0, 1, 1, 1], "start": [0.5, 0.5, 0.5], "goal": {"box": [0, 0, 0, 1, 1, 1]}}"#;
        let SceneError::Parse(m) = err(three.to_string()) else { panic!("a parse error") };
        assert!(m.contains("3D scene") && m.contains("6 numbers"), "{m}");
        let SceneError::Parse(m) = err(SCENE.replace("\"workspace\": [", "\"workspace\": [1, ")) else {
            panic!("a parse error")
        };
        assert!(m.contains("workspace has 5 numbers"), "{m}");
        let with_waypoint = |w: &str| SCENE.replace("\"goal\"", &format!("\"waypoints\": [{w}], \"goal\""));
        assert_eq!(
            err(with_waypoint("[0, 0]")),
            SceneError::WaypointBlocked { index: 0, position: vec![0.0, 0.0], obstacle: Some(0) }
        );
        assert_eq!(err(with_waypoint("[0]")), SceneError::WaypointForm { index: 0, waypoint: vec![0.0] });
        // The messages read as before the variants.
        assert_eq!(
            err(SCENE.replace("[0, -6, 0, 1]", "[0, 0, 0, 1]")).to_string(),
            "invalid scene: start position [0.0, 0.0] is inside obstacle 0"
        );
        assert_eq!(
            err(with_waypoint("[9, 0]")).to_string(),
            "invalid scene: waypoint 0 at [9.0, 0.0] is outside the workspace"
        );
    }

    const STATE_SCENE: &str = r#"{"workspace": [0, -1.5, 6, 1.5], "coords": ["t", "theta"],
        "obstacles": [{"box": [2.0, -10, 3.0, 0.4]}],
        "start": [0, 0],
        "goal": {"box": [5.0, -0.25, 6.0, 0.25]}}"#;

    #[test]
    fn coords_are_optional_and_resolved_against_the_system() {
        // Without coords the field is not written: old files read and write unchanged.
        let s = Scene::from_json(SCENE).unwrap();
        assert_eq!(s.coords, None);
        assert!(!serde_json::to_string(&s).unwrap().contains("coords"));
        assert_eq!(s.resolve_coords(&["x".into(), "y".into()]).unwrap(), None);
        // With coords: round trip, resolution, and refusals naming the coordinate.
        let s = Scene::from_json(STATE_SCENE).unwrap();
        let back = Scene::from_json(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        let states = ["theta".to_string(), "omega".to_string()];
        assert_eq!(s.resolve_coords(&states).unwrap(), Some([Coord::Time, Coord::State(0)]));
        assert_eq!(s.point([Coord::Time, Coord::State(0)], 1.5, &[0.3, 0.0]), [1.5, 0.3]);
        let e = Scene::from_json(&STATE_SCENE.replace("\"theta\"]", "\"phi\"]"))
            .unwrap()
            .resolve_coords(&states)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`phi`") && e.contains("theta") && e.contains("omega"), "{e}");
        let e = Scene::from_json(&STATE_SCENE.replace("[\"t\", \"theta\"]", "[\"theta\", \"t\"]")).unwrap_err();
        assert!(e.to_string().contains("first coordinate"), "{e}");
        let e = Scene::from_json(&STATE_SCENE.replace("\"start\": [0, 0]", "\"start\": [0, 0, 1]"))
            .unwrap()
            .resolve_coords(&states)
            .unwrap_err();
        assert!(e.to_string().contains("3 entries"), "{e}");
        let e = Scene::from_json(&STATE_SCENE.replace("\"start\": [0, 0]", "\"start\": [2, 0]")).unwrap();
        let e = e.resolve_coords(&states).unwrap_err();
        assert!(e.to_string().contains("outside the workspace"), "{e}");
    }
}
