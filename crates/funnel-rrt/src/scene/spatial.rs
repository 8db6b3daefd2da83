//! 3D scenes: the same file as the plane's, with a workspace of six numbers.
//!
//! ```json
//! {"workspace": [-5, -5, 0, 5, 5, 4],
//!  "obstacles": [{"box": [-1, -1, 0, 1, 1, 2]},
//!                {"sphere": {"center": [3, 0, 2], "radius": 0.5}},
//!                {"cylinder": {"center": [-3, 2], "radius": 0.4, "z": [0, 3]}, "time_window": [1.0, 3.0]},
//!                {"convex": [[2, 2, 0], [3, 2, 0], [2.5, 3, 0], [2.5, 2.5, 1]]}],
//!  "start": [0, -4, 1, 0, 0, 0],
//!  "goal": {"box": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}}
//! ```
//!
//! The dimension follows from the workspace: `[xmin, ymin, zmin, xmax, ymax, zmax]` is a
//! [`SpatialScene`], `[xmin, ymin, xmax, ymax]` the plane's [`Scene`]; [`AnyScene::from_json`]
//! reads either. Obstacles are axis-aligned boxes, spheres, vertical cylinders (a disc in
//! `x`–`y` swept over `z ∈ [z₀, z₁]`) and convex hulls of points, each optionally present only in
//! a time window; the goal is a box, a sphere or a cylinder. The start is the full true state in
//! the system's state order, its first three entries the position.

use super::{Scene, SceneError, MAX_COORDINATE};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// The most points a convex obstacle may have: [`Shape3::contains`] finds the hull's facets by
/// trying every triple of points (`O(n³)`, a few milliseconds at this size; the collision tests
/// themselves only take support points, `O(n)`).
pub const MAX_CONVEX_POINTS: usize = 256;

/// The relative thickness below which a point set counts as flat: its width across the plane
/// that fits it best, over its extent.
const FLAT_RATIO: f64 = 1e-6;

/// A convex shape in space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape3 {
    /// Axis-aligned box `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    Box([f64; 6]),
    /// Ball.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius (positive).
        radius: f64,
    },
    /// Vertical cylinder `{ |(x, y) − center| ≤ radius, z₀ ≤ z ≤ z₁ }`.
    Cylinder {
        /// The axis point `[x, y]`.
        center: [f64; 2],
        /// Radius (positive).
        radius: f64,
        /// The height range `[z₀, z₁]`, `z₀ < z₁`.
        z: [f64; 2],
    },
    /// The convex hull of the points (at least 4, not all in one plane; their order does not
    /// matter, and points inside the hull are allowed).
    Convex(Vec<[f64; 3]>),
}

impl Shape3 {
    /// Checks the shape, naming it as `what` (`workspace`, `obstacle 3`, `goal`) in the error.
    fn validate(&self, what: &str) -> Result<(), SceneError> {
        let bad = |problem: String| Err(SceneError::Shape { what: what.to_string(), problem });
        let coordinates: Vec<f64> = match self {
            Shape3::Box(b) => b.to_vec(),
            Shape3::Sphere { center, radius } => vec![center[0], center[1], center[2], *radius],
            Shape3::Cylinder { center, radius, z } => vec![center[0], center[1], *radius, z[0], z[1]],
            Shape3::Convex(points) => points.iter().flatten().copied().collect(),
        };
        if let Some(x) = coordinates.iter().find(|x| x.abs() > MAX_COORDINATE) {
            return bad(format!("coordinate {x:e} is beyond ±{MAX_COORDINATE:e} (MAX_COORDINATE)"));
        }
        if coordinates.iter().any(|x| !x.is_finite()) {
            return bad(format!("{} has a non-finite number", self.kind()));
        }
        match self {
            Shape3::Box(b) => {
                if b[0] >= b[3] || b[1] >= b[4] || b[2] >= b[5] {
                    return bad(format!("box {b:?} is empty (need xmin < xmax, ymin < ymax and zmin < zmax)"));
                }
            }
            Shape3::Sphere { center, radius } => {
                if *radius <= 0.0 {
                    return bad(format!("sphere at {center:?} has radius {radius}; it must be positive"));
                }
            }
            Shape3::Cylinder { center, radius, z } => {
                if *radius <= 0.0 {
                    return bad(format!("cylinder at {center:?} has radius {radius}; it must be positive"));
                }
                if z[0] >= z[1] {
                    return bad(format!("cylinder at {center:?} has the empty height range z {z:?} (need z0 < z1)"));
                }
            }
            Shape3::Convex(points) => {
                if points.len() < 4 {
                    return bad(format!(
                        "convex hull has {} points; at least 4 not in one plane are needed",
                        points.len()
                    ));
                }
                if points.len() > MAX_CONVEX_POINTS {
                    return bad(format!(
                        "convex hull has {} points; at most {MAX_CONVEX_POINTS} (MAX_CONVEX_POINTS) are supported",
                        points.len()
                    ));
                }
                let (width, extent) = flatness(points);
                if is_flat(width, extent) {
                    return bad(format!(
                        "convex hull is flat: its {} points lie within {width:e} of a plane, for an extent of {extent:e} \
                         (a relative thickness of at least {FLAT_RATIO:e} is needed: give 4 points not in one plane)",
                        points.len()
                    ));
                }
            }
        }
        Ok(())
    }

    /// The shape's kind as the scene file names it.
    fn kind(&self) -> &'static str {
        match self {
            Shape3::Box(_) => "box",
            Shape3::Sphere { .. } => "sphere",
            Shape3::Cylinder { .. } => "cylinder",
            Shape3::Convex(_) => "convex hull",
        }
    }

    /// True if the point lies in the (closed) shape.
    ///
    /// For a convex hull, against the hull's facet planes, found by trying every triple of points
    /// (each plane offset to touch the hull, so
    /// that rounding can only let a point just outside count as inside, by about `1e-15` of the
    /// hull's extent); a hull that fails validation's degeneracy checks (fewer than 4 points,
    /// flat, non-finite, more than [`MAX_CONVEX_POINTS`]) contains nothing.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        match self {
            Shape3::Box(b) => (0..3).all(|i| b[i] <= p[i] && p[i] <= b[i + 3]),
            Shape3::Sphere { center: c, radius } => {
                (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2) <= radius * radius
            }
            Shape3::Cylinder { center: c, radius, z } => {
                (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) <= radius * radius && z[0] <= p[2] && p[2] <= z[1]
            }
            Shape3::Convex(points) => {
                if points.len() < 4
                    || points.len() > MAX_CONVEX_POINTS
                    || !points.iter().flatten().all(|x| x.is_finite())
                {
                    return false;
                }
                let (width, extent) = flatness(points);
                if is_flat(width, extent) {
                    return false;
                }
                hull_planes(points).iter().all(|(n, h)| n[0] * p[0] + n[1] * p[1] + n[2] * p[2] <= *h)
            }
        }
    }

    /// The shape's axis-aligned bounding box `[xmin, ymin, zmin, xmax, ymax, zmax]` (exact for
    /// every kind).
    pub fn aabb(&self) -> [f64; 6] {
        match self {
            Shape3::Box(b) => *b,
            Shape3::Sphere { center: c, radius: r } => [c[0] - r, c[1] - r, c[2] - r, c[0] + r, c[1] + r, c[2] + r],
            Shape3::Cylinder { center: c, radius: r, z } => [c[0] - r, c[1] - r, z[0], c[0] + r, c[1] + r, z[1]],
            Shape3::Convex(points) => points.iter().fold(
                [f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY],
                |b, p| [b[0].min(p[0]), b[1].min(p[1]), b[2].min(p[2]), b[3].max(p[0]), b[4].max(p[1]), b[5].max(p[2])],
            ),
        }
    }
}

/// `(width, extent)` of a finite point set: `width` its thickness across the plane that fits it
/// best (the normal is the eigenvector of the scatter matrix with the smallest eigenvalue),
/// `extent` the largest distance of a point from the centroid. The set is flat when
/// `width ≤ FLAT_RATIO · extent`.
fn flatness(points: &[[f64; 3]]) -> (f64, f64) {
    let n = points.len() as f64;
    let mean = [0, 1, 2].map(|i| points.iter().map(|p| p[i]).sum::<f64>() / n);
    let mut scatter = Matrix3::zeros();
    let mut extent = 0.0f64;
    for p in points {
        let d = nalgebra::Vector3::new(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
        scatter += d * d.transpose();
        extent = extent.max(d.norm());
    }
    let Some(eigen) = scatter.try_symmetric_eigen(f64::EPSILON, 10_000) else {
        return (0.0, extent);
    };
    let k = eigen.eigenvalues.imin();
    let normal = eigen.eigenvectors.column(k);
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        let s = normal[0] * (p[0] - mean[0]) + normal[1] * (p[1] - mean[1]) + normal[2] * (p[2] - mean[2]);
        (lo.min(s), hi.max(s))
    });
    (hi - lo, extent)
}

/// `width ≤ FLAT_RATIO · extent`, or undecidable (a NaN).
fn is_flat(width: f64, extent: f64) -> bool {
    width.is_nan() || width <= FLAT_RATIO * extent
}

/// The facet planes of the convex hull of the points, as `(n, h)` with `conv ⊆ { y : n·y ≤ h }`.
///
/// Every triple of points that is not (nearly) collinear spans a plane; it is kept, facing
/// either way, when no point lies beyond it by more than `1e-9` of the set's extent, and its
/// offset is then taken as `h = maxᵢ n·pᵢ` — so *every* kept plane bounds the hull, whatever the
/// rounding, and the facets of the hull are among them (a facet holds three non-collinear hull
/// points, and its plane leaves no point beyond it). The intersection of the half-spaces is
/// therefore the hull, enlarged only by the rounding of the facet normals. `O(n³)` triples; a
/// triple is dropped at the first two points on either side of its plane, which for most triples
/// comes within a few points. Parry3d's quickhull was the first choice, but on random point sets
/// parry3d-f64 0.31.1 returns, now and then, facets with input points up to a few per cent of
/// the extent beyond them, which would make a hull contain what lies outside it.
pub(crate) fn hull_planes(points: &[[f64; 3]]) -> Vec<([f64; 3], f64)> {
    let n = points.len();
    let extent = {
        let p0 = points.first().copied().unwrap_or([0.0; 3]);
        points.iter().map(|p| dist(*p, p0)).fold(0.0f64, f64::max)
    };
    let tol = 1e-9 * extent;
    let mut planes: Vec<([f64; 3], f64)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (a, b, c) = (points[i], points[j], points[k]);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let normal = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
                let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
                if len.is_nan() || len <= 1e-12 * extent * extent {
                    continue; // (nearly) collinear: no plane of its own
                }
                let unit = normal.map(|x| x / len);
                let offset = |p: &[f64; 3]| unit[0] * (p[0] - a[0]) + unit[1] * (p[1] - a[1]) + unit[2] * (p[2] - a[2]);
                let (mut above, mut below) = (false, false);
                for p in points {
                    let s = offset(p);
                    above |= s > tol;
                    below |= s < -tol;
                    if above && below {
                        break;
                    }
                }
                if above && below {
                    continue;
                }
                for (facing, keep) in [(unit, !above), (unit.map(|x| -x), !below)] {
                    if !keep || planes.iter().any(|(m, _)| dist(*m, facing) < 1e-12) {
                        continue;
                    }
                    let h = points
                        .iter()
                        .map(|p| facing[0] * p[0] + facing[1] * p[1] + facing[2] * p[2])
                        .fold(f64::NEG_INFINITY, f64::max);
                    planes.push((facing, h));
                }
            }
        }
    }
    planes
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// An obstacle in space: a shape, present always or only during a time window.
///
/// Written as the shape's key and, optionally, `time_window` in one object. Reading refuses an
/// object that names no shape, two shapes or an unknown key (serde's `flatten`, which the plane's
/// `Obstacle` uses, would keep the first shape and drop the rest without a word).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Obstacle3 {
    /// The obstacle's shape.
    #[serde(flatten)]
    pub shape: Shape3,
    /// `[t_start, t_end]` when the obstacle is present; always present if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_window: Option<[f64; 2]>,
}

impl<'de> Deserialize<'de> for Obstacle3 {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let (shape, time_window) = super::one_shape(deserializer, "`box`, `sphere`, `cylinder` or `convex`")?;
        Ok(Obstacle3 { shape, time_window })
    }
}

impl Obstacle3 {
    /// True if the obstacle is present at time `t`.
    pub fn active_at(&self, t: f64) -> bool {
        self.time_window.is_none_or(|w| w[0] <= t && t <= w[1])
    }
}

/// A planning scene in space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialScene {
    /// Workspace bounds `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    pub workspace: [f64; 6],
    /// Obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle3>,
    /// Start state (in the system's state order; the first three entries are the position).
    pub start: Vec<f64>,
    /// Goal region for the position: a box, a sphere or a cylinder.
    pub goal: Shape3,
    /// Waypoints: positions the plan passes through, in order after the start, each
    /// `[x, y, z]` optionally followed by further reference coordinates (the planner's to
    /// interpret). Absent: not written.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub waypoints: Vec<Vec<f64>>,
}

impl SpatialScene {
    /// Reads and validates a 3D scene from JSON. A workspace of another length than 6 is
    /// refused naming its length (a plane's scene is read by [`Scene::from_json`] or
    /// [`AnyScene::from_json`]).
    pub fn from_json(text: &str) -> Result<Self, SceneError> {
        funnel_core::json::check_unique_keys(text).map_err(SceneError::Parse)?;
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        if let Some(n) = workspace_numbers(&value).filter(|&n| n != 6) {
            return Err(SceneError::Parse(format!(
                "workspace has {n} numbers: a 3D scene needs 6, [xmin, ymin, zmin, xmax, ymax, zmax]"
            )));
        }
        let s: SpatialScene = serde_json::from_value(value).map_err(|e| SceneError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every shape and time window, that the goal is a box, a sphere or a cylinder and
    /// meets the workspace, the waypoints (finite, inside the workspace, not in a permanent
    /// obstacle), and the start (finite, inside the workspace, not in an obstacle present at
    /// `t = 0`).
    pub fn validate(&self) -> Result<(), SceneError> {
        let workspace = Shape3::Box(self.workspace);
        workspace.validate("workspace")?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.shape.validate(&format!("obstacle {i}"))?;
            if let Some(w) = o.time_window {
                if !(w[0].is_finite() && w[1].is_finite() && w[0] <= w[1]) {
                    return Err(SceneError::TimeWindow { obstacle: i, window: w });
                }
            }
        }
        self.goal.validate("goal")?;
        let goal_error = |problem: &str| Err(SceneError::Shape { what: "goal".into(), problem: problem.into() });
        if matches!(self.goal, Shape3::Convex(_)) {
            return goal_error("a convex hull cannot be a goal: give a box, a sphere or a cylinder");
        }
        let g = self.goal.aabb();
        let w = self.workspace;
        if (0..3).any(|i| g[i] > w[i + 3] || w[i] > g[i + 3]) {
            return goal_error("lies outside the workspace");
        }
        for (i, wp) in self.waypoints.iter().enumerate() {
            if wp.len() < 3 || wp.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
                return Err(SceneError::Shape {
                    what: format!("waypoint {i}"),
                    problem: format!(
                        "{wp:?}: give [x, y, z], optionally followed by further reference coordinates, all finite and \
                         within ±{MAX_COORDINATE:e} (MAX_COORDINATE)"
                    ),
                });
            }
            let p = [wp[0], wp[1], wp[2]];
            if !workspace.contains(p) {
                return Err(SceneError::WaypointBlocked { index: i, position: p.to_vec(), obstacle: None });
            }
            if let Some(j) = self.obstacles.iter().position(|o| o.time_window.is_none() && o.shape.contains(p)) {
                return Err(SceneError::WaypointBlocked { index: i, position: p.to_vec(), obstacle: Some(j) });
            }
        }
        if self.start.len() < 3 || self.start.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
            return Err(SceneError::Start {
                start: self.start.clone(),
                problem: format!("needs at least a finite position [x, y, z], every entry within ±{MAX_COORDINATE:e}"),
            });
        }
        let p = [self.start[0], self.start[1], self.start[2]];
        if !workspace.contains(p) {
            return Err(SceneError::StartBlocked { position: p.to_vec(), coords: None, obstacle: None });
        }
        if let Some(i) = self.obstacles.iter().position(|o| o.active_at(0.0) && o.shape.contains(p)) {
            return Err(SceneError::StartBlocked { position: p.to_vec(), coords: None, obstacle: Some(i) });
        }
        Ok(())
    }
}

/// The length of the document's `workspace` array, if it has one.
fn workspace_numbers(value: &serde_json::Value) -> Option<usize> {
    value.get("workspace")?.as_array().map(Vec::len)
}

/// A scene of either dimension, as the workspace's length says.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum AnyScene {
    /// A scene in the plane (a workspace of 4 numbers).
    Planar(Scene),
    /// A scene in space (a workspace of 6 numbers).
    Spatial(SpatialScene),
}

impl From<Scene> for AnyScene {
    fn from(s: Scene) -> Self {
        AnyScene::Planar(s)
    }
}

impl From<SpatialScene> for AnyScene {
    fn from(s: SpatialScene) -> Self {
        AnyScene::Spatial(s)
    }
}

impl AnyScene {
    /// Reads and validates a scene of either dimension: a workspace of 4 numbers is the plane's
    /// [`Scene`] (read exactly as [`Scene::from_json`] reads it), 6 numbers a [`SpatialScene`];
    /// another length is refused naming it. Serialising writes the scene back as it was read.
    pub fn from_json(text: &str) -> Result<Self, SceneError> {
        funnel_core::json::check_unique_keys(text).map_err(SceneError::Parse)?;
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        match workspace_numbers(&value) {
            Some(6) => SpatialScene::from_json(text).map(AnyScene::Spatial),
            Some(4) | None => Scene::from_json(text).map(AnyScene::Planar),
            Some(n) => Err(SceneError::Parse(format!("workspace has {n} numbers: give 4 (a plane) or 6 (3D)"))),
        }
    }

    /// The dimension of the workspace: 2 or 3.
    pub fn dimension(&self) -> usize {
        match self {
            AnyScene::Planar(_) => 2,
            AnyScene::Spatial(_) => 3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"{"workspace": [-5, -5, 0, 5, 5, 4],
        "obstacles": [{"box": [-1, -1, 0, 1, 1, 2]},
                      {"sphere": {"center": [3, 0, 2], "radius": 0.5}},
                      {"cylinder": {"center": [-3, 2], "radius": 0.4, "z": [0, 3]}, "time_window": [1.0, 3.0]},
                      {"convex": [[2, 2, 0], [3, 2, 0], [2.5, 3, 0], [2.5, 2.5, 1]]}],
        "start": [0, -4, 1, 0, 0, 0],
        "goal": {"box": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}}"#;

    #[test]
    fn a_spatial_scene_round_trips_and_answers_queries() {
        let s = SpatialScene::from_json(SCENE).unwrap();
        assert_eq!(s.obstacles.len(), 4);
        assert!(s.obstacles[0].shape.contains([0.5, 0.5, 1.5]));
        assert!(!s.obstacles[0].shape.contains([0.5, 0.5, 2.5]));
        assert!(s.obstacles[1].shape.contains([3.0, 0.4, 2.2]));
        assert!(!s.obstacles[1].shape.contains([3.0, 0.4, 2.4]));
        assert!(s.obstacles[2].shape.contains([-3.3, 2.0, 2.9]) && !s.obstacles[2].shape.contains([-3.3, 2.0, 3.1]));
        assert!(!s.obstacles[2].active_at(0.5) && s.obstacles[2].active_at(2.0));
        assert!(s.obstacles[3].shape.contains([2.5, 2.4, 0.2]));
        assert!(!s.obstacles[3].shape.contains([2.5, 2.4, 0.9]), "above the slanted face");
        assert!(s.obstacles[3].shape.contains([2.5, 2.5, 1.0]), "the apex");
        let text = serde_json::to_string(&s).unwrap();
        assert!(!text.contains("waypoints") && text.contains("\"time_window\":[1.0,3.0]"), "{text}");
        assert_eq!(SpatialScene::from_json(&text).unwrap(), s);
        // Through the reader of either dimension, and back.
        let any = AnyScene::from_json(SCENE).unwrap();
        assert_eq!(any, AnyScene::Spatial(s.clone()));
        assert_eq!(any.dimension(), 3);
        assert_eq!(serde_json::to_string(&any).unwrap(), text);
        // Waypoints and a sphere or cylinder goal.
        let more = SCENE
            .replace(
                "\"goal\": {\"box\": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}",
                "\"goal\": {\"sphere\": {\"center\": [0, 4, 1], \"radius\": 0.5}}",
            )
            .replace("\"start\"", "\"waypoints\": [[0, -2, 3], [4, 4, 1, 0.5]], \"start\"");
        let s = SpatialScene::from_json(&more).unwrap();
        assert_eq!(s.waypoints, vec![vec![0.0, -2.0, 3.0], vec![4.0, 4.0, 1.0, 0.5]]);
        assert_eq!(SpatialScene::from_json(&serde_json::to_string(&s).unwrap()).unwrap(), s);
        let cylinder_goal = SCENE.replace(
            "\"goal\": {\"box\": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}",
            "\"goal\": {\"cylinder\": {\"center\": [0, 4], \"radius\": 0.5, \"z\": [0, 2]}}",
        );
        assert!(SpatialScene::from_json(&cylinder_goal).is_ok());
    }

    #[test]
    fn planar_scenes_read_through_either_reader_unchanged() {
        let planar = r#"{"workspace": [-5, -8, 5, 8],
            "obstacles": [{"box": [-1, -1, 1, 1]}, {"disc": {"center": [0, 4], "radius": 0.5}, "time_window": [1.0, 3.0]}],
            "start": [0, -6, 0, 1],
            "goal": {"box": [-0.5, 5.5, 0.5, 6.5]}}"#;
        let any = AnyScene::from_json(planar).unwrap();
        let scene = Scene::from_json(planar).unwrap();
        assert_eq!(any.dimension(), 2);
        assert_eq!(serde_json::to_string(&any).unwrap(), serde_json::to_string(&scene).unwrap());
        assert_eq!(any, AnyScene::Planar(scene));
        // A plane's errors come out as Scene::from_json gives them.
        let bad = planar.replace("[0, -6, 0, 1]", "[0, 0, 0, 1]");
        assert_eq!(AnyScene::from_json(&bad).unwrap_err(), Scene::from_json(&bad).unwrap_err());
        let missing = planar.replace("\"workspace\"", "\"work\"");
        assert_eq!(AnyScene::from_json(&missing).unwrap_err(), Scene::from_json(&missing).unwrap_err());
    }

    #[test]
    fn bad_spatial_scenes_name_the_problem() {
        let ws = "[-5, -5, 0, 5, 5, 4]";
        let cases: Vec<(String, &str)> = vec![
            (SCENE.replace(ws, "[-5, -5, 0, 5, 5]"), "workspace has 5 numbers: give 4 (a plane) or 6 (3D)"),
            (SCENE.replace(ws, "[-5, -5, 0, 5, 5, 4, 1]"), "workspace has 7 numbers: give 4 (a plane) or 6 (3D)"),
            (SCENE.replace(ws, "[-5, -5, 4, 5, 5, 0]"), "workspace: box [-5.0, -5.0, 4.0, 5.0, 5.0, 0.0] is empty"),
            (SCENE.replace(ws, "[-1e308, -5, 0, 5, 5, 4]"), "workspace: coordinate -1e308 is beyond ±1e9"),
            (SCENE.replace("[-1, -1, 0, 1, 1, 2]", "[-1, -1, 2, 1, 1, 0]"), "obstacle 0: box"),
            (SCENE.replace("\"radius\": 0.5}", "\"radius\": 0}"), "obstacle 1: sphere at [3.0, 0.0, 2.0] has radius 0"),
            (
                SCENE.replace("\"radius\": 0.4", "\"radius\": -0.4"),
                "obstacle 2: cylinder at [-3.0, 2.0] has radius -0.4",
            ),
            (
                SCENE.replace("\"z\": [0, 3]", "\"z\": [3, 3]"),
                "obstacle 2: cylinder at [-3.0, 2.0] has the empty height range",
            ),
            (SCENE.replace("[1.0, 3.0]", "[3.0, 1.0]"), "obstacle 2: time window [3.0, 1.0] is not valid"),
            (SCENE.replace(", [2.5, 2.5, 1]]", "]"), "obstacle 3: convex hull has 3 points; at least 4"),
            (SCENE.replace("[2.5, 2.5, 1]]", "[2.5, 2.5, 0]]"), "obstacle 3: convex hull is flat"),
            (SCENE.replace("[2.5, 2.5, 1]]", "[2.5, 2.5, 1e-8]]"), "obstacle 3: convex hull is flat"),
            (
                SCENE.replace("[0, -4, 1, 0, 0, 0]", "[0, 0, 1, 0, 0, 0]"),
                "start position [0.0, 0.0, 1.0] is inside obstacle 0",
            ),
            (
                SCENE.replace("[0, -4, 1, 0, 0, 0]", "[0, -4, 5, 0, 0, 0]"),
                "start position [0.0, -4.0, 5.0] is outside the workspace",
            ),
            (SCENE.replace("[0, -4, 1, 0, 0, 0]", "[0, -4]"), "needs at least a finite position [x, y, z]"),
            (SCENE.replace("[0, -4, 1, 0, 0, 0]", "[0, -4, 1, 1e300]"), "within ±1e9"),
            (SCENE.replace("\"start\"", "\"begin\""), "unknown field `begin`"),
            (SCENE.replace("\"sphere\"", "\"ball\""), "unknown variant `ball`"),
            (
                SCENE.replace("{\"box\": [-1, -1, 0, 1, 1, 2]}", "{\"box\": [-1, -1, 0, 1, 1, 2], \"colour\": 1}"),
                "this one has [\"box\", \"colour\"]",
            ),
            (
                SCENE.replace(
                    "{\"box\": [-1, -1, 0, 1, 1, 2]}",
                    "{\"box\": [-1, -1, 0, 1, 1, 2], \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1}}",
                ),
                "this one has [\"box\", \"sphere\"]",
            ),
            (SCENE.replace("{\"box\": [-1, -1, 0, 1, 1, 2]}", "{\"time_window\": [0, 1]}"), "this one has []"),
            (SCENE.replace("\"time_window\": [1.0, 3.0]", "\"time_window\": [1.0]"), "time_window: invalid length 1"),
            (SCENE.replace("\"radius\": 0.5}", "\"radius\": 0.5, \"colour\": 1}"), "unknown field `colour`"),
            (
                SCENE.replace("{\"box\": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}", "{\"box\": [6, 6, 0, 7, 7, 1]}"),
                "goal: lies outside the workspace",
            ),
            (
                SCENE.replace(
                    "{\"box\": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]}",
                    "{\"convex\": [[0, 0, 3], [1, 0, 3], [0, 1, 3], [0, 0, 4]]}",
                ),
                "goal: a convex hull cannot be a goal",
            ),
            (
                SCENE.replace("\"start\"", "\"waypoints\": [[0, 0]], \"start\""),
                "waypoint 0: [0.0, 0.0]: give [x, y, z]",
            ),
            (
                SCENE.replace("\"start\"", "\"waypoints\": [[0, 0, 1]], \"start\""),
                "waypoint 0 at [0.0, 0.0, 1.0] is inside obstacle 0",
            ),
            (
                SCENE.replace("\"start\"", "\"waypoints\": [[0, 0, 9]], \"start\""),
                "waypoint 0 at [0.0, 0.0, 9.0] is outside the workspace",
            ),
            (
                SCENE.replace(
                    "\"start\": [0, -4, 1, 0, 0, 0],",
                    "\"start\": [0, -4, 1, 0, 0, 0], \"start\": [0, -4, 1],",
                ),
                "appears twice",
            ),
        ];
        for (text, why) in cases {
            let e = AnyScene::from_json(&text).unwrap_err().to_string();
            assert!(e.contains(why), "{why}: {e}");
            // SpatialScene::from_json says the same (or, for a workspace of the wrong length, why).
            let direct = SpatialScene::from_json(&text).unwrap_err().to_string();
            assert!(direct.contains(why) || direct.contains("a 3D scene needs 6"), "{why}: {direct}");
        }
        // A plane's workspace handed to the 3D reader.
        let planar = r#"{"workspace": [-5, -8, 5, 8], "start": [0, 0], "goal": {"box": [0, 0, 1, 1]}}"#;
        let e = SpatialScene::from_json(planar).unwrap_err().to_string();
        assert!(e.contains("workspace has 4 numbers: a 3D scene needs 6"), "{e}");
    }

    #[test]
    fn bad_spatial_scenes_are_typed_with_the_parts_they_name() {
        let err = |text: String| SpatialScene::from_json(&text).unwrap_err();
        assert_eq!(
            err(SCENE.replace("[0, -4, 1, 0, 0, 0]", "[0, 0, 1, 0, 0, 0]")),
            SceneError::StartBlocked { position: vec![0.0, 0.0, 1.0], coords: None, obstacle: Some(0) }
        );
        assert_eq!(
            err(SCENE.replace("[1.0, 3.0]", "[3.0, 1.0]")),
            SceneError::TimeWindow { obstacle: 2, window: [3.0, 1.0] }
        );
        assert!(matches!(
            err(SCENE.replace("[2.5, 2.5, 1]]", "[2.5, 2.5, 0]]")),
            SceneError::Shape { what, .. } if what == "obstacle 3"
        ));
        assert!(matches!(err(SCENE.replace("\"start\"", "\"begin\"")), SceneError::Parse(_)));
        // The start inside the cylinder, which is absent at t = 0: valid.
        assert!(SpatialScene::from_json(&SCENE.replace("[0, -4, 1, 0, 0, 0]", "[-3, 2, 1, 0, 0, 0]")).is_ok());
        // A waypoint there is refused only by permanent obstacles: also valid.
        assert!(SpatialScene::from_json(&SCENE.replace("\"start\"", "\"waypoints\": [[-3, 2, 1]], \"start\"")).is_ok());
        // Inside the hull.
        assert_eq!(
            err(SCENE.replace("[0, -4, 1, 0, 0, 0]", "[2.5, 2.4, 0.2]")),
            SceneError::StartBlocked { position: vec![2.5, 2.4, 0.2], coords: None, obstacle: Some(3) }
        );
    }

    #[test]
    fn the_hull_planes_bound_the_hull_exactly() {
        // The unit cube given by its corners, its face centres and its centre (coplanar points,
        // interior points): six facets, and containment is the cube.
        let mut points = Vec::new();
        for i in 0..8 {
            points.push([(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]);
        }
        points.extend([[0.5, 0.5, 0.0], [0.5, 0.5, 1.0], [0.0, 0.5, 0.5], [1.0, 0.5, 0.5], [0.5, 0.5, 0.5]]);
        let planes = hull_planes(&points);
        assert_eq!(planes.len(), 6, "{planes:?}");
        let cube = Shape3::Convex(points);
        for (p, inside) in [
            ([0.5, 0.5, 0.5], true),
            ([1.0, 1.0, 1.0], true),
            ([1.0, 0.3, 0.0], true),
            ([1.0 + 1e-9, 0.3, 0.5], false),
            ([0.5, -1e-9, 0.5], false),
            ([2.0, 2.0, 2.0], false),
        ] {
            assert_eq!(cube.contains(p), inside, "{p:?}");
        }
        // Degenerate hulls contain nothing.
        assert!(!Shape3::Convex(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
            .contains([0.2, 0.2, 0.0]));
        assert!(!Shape3::Convex(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).contains([0.2, 0.2, 0.0]));
        assert!(
            !Shape3::Convex(vec![[f64::NAN; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).contains([0.1; 3])
        );
    }

    #[test]
    fn the_hull_planes_agree_with_a_tetrahedral_decomposition_on_random_sets() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let n = rng.gen_range(4..12);
            let points: Vec<[f64; 3]> = (0..n).map(|_| [0, 1, 2].map(|_| rng.gen_range(-1.0..1.0))).collect();
            let hull = Shape3::Convex(points.clone());
            for _ in 0..50 {
                let p = [0, 1, 2].map(|_| rng.gen_range(-1.2..1.2));
                // p ∈ conv(points) ⇔ p lies in a tetrahedron of four of the points (Carathéodory).
                let mut in_some = false;
                'search: for a in 0..n {
                    for b in a + 1..n {
                        for c in b + 1..n {
                            for d in c + 1..n {
                                if in_tetrahedron(p, [points[a], points[b], points[c], points[d]]) {
                                    in_some = true;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
                assert_eq!(hull.contains(p), in_some, "{p:?} in the hull of {points:?}");
            }
        }
    }

    /// The signed volumes of `p` with each face of the tetrahedron all have the tetrahedron's
    /// sign (a point exactly on a face is a measure-zero event for random points).
    fn in_tetrahedron(p: [f64; 3], t: [[f64; 3]; 4]) -> bool {
        let vol = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
            u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
        };
        let total = vol(t[0], t[1], t[2], t[3]);
        if total == 0.0 {
            return false;
        }
        let parts =
            [vol(p, t[1], t[2], t[3]), vol(t[0], p, t[2], t[3]), vol(t[0], t[1], p, t[3]), vol(t[0], t[1], t[2], p)];
        parts.iter().all(|v| v * total >= 0.0)
    }
}
