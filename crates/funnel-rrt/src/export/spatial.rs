//! Pictures and logs of a view in space: a 3D scene, and along it, when there is one, a
//! reference path and the funnel's ellipsoidal cross-sections ([`SpatialView`]).
//! [`SpatialView::of_scene`] is the scene alone; [`SpatialView::of_plan`] a plan in space —
//! the reference position and the funnel's cross-section at every reference sample, as
//! [`super::PlanView::of`] in the plane (no thinning: one ellipsoid per sample), and the
//! heading of each sample for a system that has one.
//!
//! * MCAP ([`write_spatial_mcap`]) with Foxglove's `foxglove.SceneUpdate` on the topics of the
//!   plane's exporter ([`super::mcap`]): [`super::mcap::TOPIC_OBSTACLES`] carries the workspace
//!   (its twelve edges), the goal and every obstacle as a primitive — a box as a cube, a sphere
//!   as a sphere, a vertical cylinder as a cylinder, a convex hull as a triangle list of its
//!   facets — with `kind` in each entity's metadata (`box`, `sphere`, `cylinder`, `convex`,
//!   `goal`, `workspace`; windowed obstacles added at their window's start and deleted at its
//!   end); [`super::mcap::TOPIC_REFERENCE`] the reference as a 3D line strip;
//!   [`super::mcap::TOPIC_FUNNEL`] one ellipsoid per cross-section at its time (entity `funnel`,
//!   a sphere primitive scaled to the semi-axes and turned to the principal axes, each
//!   replacing the one before) and, at 0 and kept for the whole log, the tube: the
//!   cross-sections at once as faint spheres, spaced along the path by a semi-axis so that
//!   they stay translucent (entity `funnel/tube`, `sections` in its metadata), so the whole
//!   funnel is in view while the current cross-section moves through it; [`super::mcap::TOPIC_VEHICLE`]
//!   the vehicle moving with time, one update per reference sample at its time (entity
//!   `vehicle`, replaced each time): a box at the reference position, 1.2 % of the
//!   workspace's longest side wide, twice as long as wide and turned by the yaw about `z`
//!   when the view has a heading ([`SpatialView::yaw`]), a flat square box, axis-aligned,
//!   when not. A view without a reference (a scene alone) writes neither the tube nor the
//!   vehicle, so a scene's file is as before.
//! * SVG ([`spatial_svg`]): a top view (`x` across, `y` up) beside a side view (`x` across,
//!   `z` up). A shape's view is its projection: a cylinder is a disc from above and a rectangle
//!   from the side, a sphere a disc in both, a hull the 2D hull of its projected points; an
//!   ellipsoid `{(y − c)ᵀΣ⁻¹(y − c) ≤ 1}` projects onto coordinates `(i, j)` as the ellipse with
//!   centre `(c_i, c_j)` and shape the `2 × 2` block `Σ_{ij}` (the support function of a
//!   projection is the restriction of the support function, `h(u) = √(uᵀΣu)`). The funnel is
//!   drawn by the tube's cross-sections (spaced along the path by a semi-axis, as in the MCAP).
//!
//! As the plane's exporters: non-finite numbers drop the element they belong to and never
//! panic; files are written atomically.

use super::mcap::{
    entity, kv, nanos, pose, record, windowed, ExportError, Payload, SceneTopic, FUNNEL, GOAL, OBSTACLE, REFERENCE,
    TIMED_OBSTACLE, WORKSPACE,
};
use super::write_atomic;
use crate::collision::Ellipsoid;
use crate::plan::{PlanError, SpatialPlan};
use crate::scene::{Shape3, SpatialScene};
use crate::section3::{position_space, SpatialSection};
use foxglove::messages::{
    line_primitive, CubePrimitive, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TriangleListPrimitive, Vector3,
};
use std::fmt::Write as _;
use std::path::Path;

/// What a picture in space shows: the scene, and optionally a reference path and the funnel's
/// cross-sections along it (each `(plan time, …)`, in time order).
#[derive(Clone, Debug)]
pub struct SpatialView<'a> {
    /// The scene.
    pub scene: &'a SpatialScene,
    /// The reference position at every sample, `(plan time, [x, y, z])`; may be empty.
    pub reference: Vec<(f64, [f64; 3])>,
    /// The funnel's position cross-section at reference samples; may be empty.
    pub sections: Vec<(f64, Ellipsoid)>,
    /// The vehicle's yaw at each reference sample, parallel to `reference`: the angle of its
    /// direction of travel `t(h)` ([`funnel_core::HeadingConvention::axes`] at the heading `h`)
    /// from the world `x` axis, counter-clockwise, `atan2(t_y, t_x)`. Empty when the system has
    /// no heading: the vehicle is then drawn axis-aligned.
    pub yaw: Vec<f64>,
}

impl<'a> SpatialView<'a> {
    /// The scene alone.
    pub fn of_scene(scene: &'a SpatialScene) -> Self {
        Self { scene, reference: Vec::new(), sections: Vec::new(), yaw: Vec::new() }
    }

    /// The picture of a plan in space, as [`super::PlanView::of`] draws one in the plane: the
    /// reference position `(x_r, y_r, z_r)` (the system's three position states,
    /// [`crate::section3::position_space`]) at every sample of [`SpatialPlan::samples`], and
    /// the funnel's cross-section there, [`SpatialSection::at`] of the segment's generator at
    /// clock `clock0 + dt·j` for the segment's `j`-th state (each generator's section built
    /// once). A sample whose state gives no ellipsoid (a non-finite number, a state too short)
    /// has no cross-section, as in the plane; a reference position with a non-finite number is
    /// kept and dropped by the drawings. With a heading state in the system's frame, `yaw`
    /// holds the heading of every sample (see the field).
    ///
    /// An error names what is missing: the plan's system (generators that cannot be built or
    /// disagree), three position states, a generator's cross-section, a segment or a segment's
    /// states, a segment's generator.
    pub fn of_plan(plan: &'a SpatialPlan) -> Result<Self, PlanError> {
        let system = plan.system()?;
        let space = position_space(&system).map_err(PlanError::Unsupported)?;
        let sections = plan
            .generators
            .iter()
            .enumerate()
            .map(|(i, g)| {
                SpatialSection::new(g, &system)
                    .map_err(|e| PlanError::Evaluation(format!("generator {i}'s 3D cross-section: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // `samples` counts on every segment having a state and naming a generator; a plan
        // built in memory need not (a read plan is validated), so say which one does not.
        if plan.segments.is_empty() {
            return Err(PlanError::Inconsistent { segment: None, problem: "the plan has no segment".into() });
        }
        for (k, s) in plan.segments.iter().enumerate() {
            if s.states.is_empty() {
                return Err(PlanError::Inconsistent { segment: Some(k), problem: format!("segment {k} has no state") });
            }
            if s.generator >= sections.len() {
                return Err(PlanError::Inconsistent {
                    segment: Some(k),
                    problem: format!("segment {k} names generator {}, the plan has {}", s.generator, sections.len()),
                });
            }
        }
        let heading = system.frame().and_then(|f| f.heading);
        let p = space.position;
        let mut view = SpatialView::of_scene(&plan.scene);
        for (t, k, j) in plan.samples() {
            let s = &plan.segments[k];
            let x = &s.states[j];
            let at = |i: usize| x.get(i).copied().unwrap_or(f64::NAN);
            view.reference.push((t, [at(p[0]), at(p[1]), at(p[2])]));
            if let Some(e) = sections[s.generator].at(s.clock0 + s.dt * j as f64, x) {
                view.sections.push((t, e));
            }
            if let Some(h) = heading {
                let (tv, _) = h.convention.axes(at(h.state));
                view.yaw.push(tv[1].atan2(tv[0]));
            }
        }
        Ok(view)
    }
}

fn finite3(p: [f64; 3]) -> bool {
    p.iter().all(|x| x.is_finite())
}

/// Writes the view as an MCAP file at `path`, atomically (see the module doc).
pub fn write_spatial_mcap(view: &SpatialView, path: &Path) -> Result<(), ExportError> {
    let bytes = record(&events(view)).map_err(|cause| ExportError::Encode { path: path.to_path_buf(), cause })?;
    write_atomic(path, &bytes).map_err(|cause| ExportError::Io { path: path.to_path_buf(), cause })
}

/// Every message in time order.
fn events(view: &SpatialView) -> Vec<(u64, Payload)> {
    let scene = view.scene;
    let mut ev: Vec<(u64, Payload)> = Vec::new();
    let mut entities = Vec::new();
    if let Some(edges) = box_edges(scene.workspace) {
        let mut e = entity("workspace", 0, "workspace");
        e.lines.push(line3(line_primitive::Type::LineList, &edges, WORKSPACE));
        entities.push(e);
    }
    if let Some(mut e) = shape_entity("goal", &scene.goal, 0, GOAL) {
        e.metadata.push(kv("role", "goal"));
        entities.push(e);
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        if o.time_window.is_none() {
            entities.extend(shape_entity(&format!("obstacle/{i}"), &o.shape, 0, OBSTACLE));
        }
    }
    ev.push((0, Payload::Scene(SceneTopic::Obstacles, SceneUpdate { deletions: vec![], entities })));
    for (i, o) in scene.obstacles.iter().enumerate() {
        let Some(w) = o.time_window else { continue };
        ev.extend(windowed(&format!("obstacle/{i}"), w, |id, start| shape_entity(id, &o.shape, start, TIMED_OBSTACLE)));
    }
    if !view.reference.is_empty() {
        let mut e = entity("reference", 0, "reference");
        let mut part: Vec<[f64; 3]> = Vec::new();
        for &(_, p) in &view.reference {
            if finite3(p) {
                part.push(p);
            } else if part.len() >= 2 {
                e.lines.push(line3(line_primitive::Type::LineStrip, &std::mem::take(&mut part), REFERENCE));
            } else {
                part.clear();
            }
        }
        if part.len() >= 2 {
            e.lines.push(line3(line_primitive::Type::LineStrip, &part, REFERENCE));
        }
        ev.push((0, Payload::Scene(SceneTopic::Reference, SceneUpdate { deletions: vec![], entities: vec![e] })));
    }
    // The tube: the cross-sections at once, faint, from the start, so the whole funnel is in
    // view while the current cross-section (entity `funnel`, below) moves through it.
    let drawable: Vec<&Ellipsoid> = view
        .sections
        .iter()
        .filter(|(t, _)| t.is_finite())
        .map(|(_, e)| e)
        .filter(|e| ellipsoid_primitive(e).is_some())
        .collect();
    let tube: Vec<SpherePrimitive> = tube_sections(&drawable)
        .into_iter()
        .filter_map(ellipsoid_primitive)
        .map(|s| SpherePrimitive { color: Some(TUBE), ..s })
        .collect();
    if !tube.is_empty() {
        let mut e = entity("funnel/tube", 0, "funnel tube");
        e.metadata.push(kv("sections", &tube.len().to_string()));
        e.spheres = tube;
        ev.push((0, Payload::Scene(SceneTopic::Funnel, SceneUpdate { deletions: vec![], entities: vec![e] })));
    }
    // The vehicle: one update per reference sample, the same id each time so each replaces
    // the one before; turned to the heading when there is one.
    let size = vehicle_size(scene.workspace);
    for (k, &(t, p)) in view.reference.iter().enumerate() {
        if !(t.is_finite() && finite3(p)) {
            continue;
        }
        let yaw = view.yaw.get(k).copied();
        if yaw.is_some_and(|y| !y.is_finite()) {
            continue;
        }
        let ns = nanos(t);
        let mut e = entity("vehicle", ns, "vehicle");
        e.metadata.push(kv("t", &format!("{t}")));
        // With a heading: a box twice as long as wide, along the direction of travel. Without:
        // a flat square box, axis-aligned (the system says nothing of its attitude).
        let (dims, yaw) = match yaw {
            Some(y) => {
                e.metadata.push(kv("yaw", &format!("{y}")));
                ([2.0 * size, size, 0.5 * size], y)
            }
            None => ([size, size, 0.5 * size], 0.0),
        };
        e.cubes.push(CubePrimitive {
            pose: Some(pose(p[0], p[1], p[2], yaw)),
            size: Some(Vector3 { x: dims[0], y: dims[1], z: dims[2] }),
            color: Some(VEHICLE),
        });
        ev.push((ns, Payload::Scene(SceneTopic::Vehicle, SceneUpdate { deletions: vec![], entities: vec![e] })));
    }
    for (t, ell) in &view.sections {
        if !t.is_finite() {
            continue;
        }
        let Some(sphere) = ellipsoid_primitive(ell) else { continue };
        let ns = nanos(*t);
        let mut e = entity("funnel", ns, "funnel cross-section");
        e.metadata.push(kv("t", &format!("{t}")));
        e.metadata.push(kv("semi_axes", &format!("{:?}", ell.semi_axes())));
        e.spheres.push(sphere);
        ev.push((ns, Payload::Scene(SceneTopic::Funnel, SceneUpdate { deletions: vec![], entities: vec![e] })));
    }
    ev.sort_by_key(|(t, _)| *t);
    ev
}

/// The cross-sections the tube draws: the first, the last, and between them each whose centre
/// is at least the smallest semi-axis `a₂` of the last one kept away from that one's centre,
/// `|c_k − c_kept| ≥ a₂(kept)`.
///
/// Why: samples are much closer than a cross-section is wide (the quadrotor's plans are sampled
/// at 60 Hz and fly at up to 2 m/s, so at most about 3 cm between samples, against a funnel of
/// ±0.3 m per axis), so drawing every one stacks tens of translucent spheres at each point and
/// the tube turns opaque, hiding the vehicle; spaced by a semi-axis, a point lies in a few.
/// The per-time cross-section (entity `funnel`) is still logged at every sample.
fn tube_sections<'e>(sections: &[&'e Ellipsoid]) -> Vec<&'e Ellipsoid> {
    let mut kept: Vec<&Ellipsoid> = Vec::new();
    for (k, e) in sections.iter().enumerate() {
        let far = kept.last().is_none_or(|last| {
            let (c, d) = (e.center(), last.center());
            let gap = ((c[0] - d[0]).powi(2) + (c[1] - d[1]).powi(2) + (c[2] - d[2]).powi(2)).sqrt();
            gap >= last.semi_axes()[2]
        });
        if far || k + 1 == sections.len() {
            kept.push(e);
        }
    }
    kept
}

/// The tube's colour: the funnel's, fainter, so the current cross-section stands out in it.
const TUBE: foxglove::messages::Color = foxglove::messages::Color { a: 0.12, ..FUNNEL };
/// The vehicle's colour.
const VEHICLE: foxglove::messages::Color = foxglove::messages::Color { r: 0.83, g: 0.18, b: 0.18, a: 1.0 };

/// The vehicle's width: 1.2 % of the workspace's longest side (as the plane's reference
/// marker), so a scene of any scale shows it alike; 1 for a workspace with no finite extent.
fn vehicle_size(w: [f64; 6]) -> f64 {
    let span = (w[3] - w[0]).abs().max((w[4] - w[1]).abs()).max((w[5] - w[2]).abs());
    if span.is_finite() && span > 0.0 {
        0.012 * span
    } else {
        1.0
    }
}

/// A line through 3D points, 2 px wide on screen.
fn line3(kind: line_primitive::Type, points: &[[f64; 3]], color: foxglove::messages::Color) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
        thickness: 2.0,
        scale_invariant: true,
        points: points.iter().map(|p| Point3 { x: p[0], y: p[1], z: p[2] }).collect(),
        color: Some(color),
        ..Default::default()
    }
}

/// The twelve edges of a box `[x0, y0, z0, x1, y1, z1]` as point pairs, `None` if a number is
/// not finite or the box is empty.
fn box_edges(b: [f64; 6]) -> Option<Vec<[f64; 3]>> {
    if !(b.iter().all(|v| v.is_finite()) && b[0] < b[3] && b[1] < b[4] && b[2] < b[5]) {
        return None;
    }
    let corner = |k: usize| {
        [b[if k & 1 == 1 { 3 } else { 0 }], b[if k & 2 == 2 { 4 } else { 1 }], b[if k & 4 == 4 { 5 } else { 2 }]]
    };
    let mut out = Vec::with_capacity(24);
    for k in 0..8usize {
        for bit in [1usize, 2, 4] {
            if k & bit == 0 {
                out.push(corner(k));
                out.push(corner(k | bit));
            }
        }
    }
    Some(out)
}

/// A shape as an entity (see the module doc); `None` if it has a non-finite number or no
/// volume.
fn shape_entity(id: &str, shape: &Shape3, ns: u64, color: foxglove::messages::Color) -> Option<SceneEntity> {
    let mut e = entity(id, ns, "");
    e.metadata.clear();
    match shape {
        Shape3::Box(b) => {
            box_edges(*b)?;
            e.metadata.push(kv("kind", "box"));
            e.cubes.push(CubePrimitive {
                pose: Some(pose(0.5 * (b[0] + b[3]), 0.5 * (b[1] + b[4]), 0.5 * (b[2] + b[5]), 0.0)),
                size: Some(Vector3 { x: b[3] - b[0], y: b[4] - b[1], z: b[5] - b[2] }),
                color: Some(color),
            });
        }
        Shape3::Sphere { center, radius } => {
            if !(finite3(*center) && radius.is_finite() && *radius > 0.0) {
                return None;
            }
            e.metadata.push(kv("kind", "sphere"));
            e.spheres.push(SpherePrimitive {
                pose: Some(pose(center[0], center[1], center[2], 0.0)),
                size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: 2.0 * radius }),
                color: Some(color),
            });
        }
        Shape3::Cylinder { center, radius, z } => {
            let ok =
                center.iter().chain(z).all(|v| v.is_finite()) && radius.is_finite() && *radius > 0.0 && z[0] < z[1];
            if !ok {
                return None;
            }
            e.metadata.push(kv("kind", "cylinder"));
            e.cylinders.push(CylinderPrimitive {
                pose: Some(pose(center[0], center[1], 0.5 * (z[0] + z[1]), 0.0)),
                size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: z[1] - z[0] }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(color),
            });
        }
        Shape3::Convex(points) => {
            if points.len() < 4 || !points.iter().all(|&p| finite3(p)) {
                return None;
            }
            let tri = hull_triangles(points);
            if tri.is_empty() {
                return None;
            }
            e.metadata.push(kv("kind", "convex"));
            e.triangles.push(TriangleListPrimitive {
                pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
                points: tri.iter().map(|p| Point3 { x: p[0], y: p[1], z: p[2] }).collect(),
                color: Some(color),
                ..Default::default()
            });
        }
    }
    Some(e)
}

/// The facets of the hull of `points` as triangles (three points each, wound counter-clockwise
/// seen from outside): each facet plane of [`crate::scene::spatial::hull_planes`], its points
/// sorted by angle round their centroid, then a fan.
fn hull_triangles(points: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let scale = points.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
    let mut out = Vec::new();
    for (n, h) in crate::scene::spatial::hull_planes(points) {
        let on: Vec<[f64; 3]> = points
            .iter()
            .copied()
            .filter(|p| (n[0] * p[0] + n[1] * p[1] + n[2] * p[2] - h).abs() <= 1e-9 * scale)
            .collect();
        if on.len() < 3 {
            continue;
        }
        let k = on.len() as f64;
        let c = [
            on.iter().map(|p| p[0]).sum::<f64>() / k,
            on.iter().map(|p| p[1]).sum::<f64>() / k,
            on.iter().map(|p| p[2]).sum::<f64>() / k,
        ];
        // A basis (u, v) of the plane with u × v = n, so increasing angle is counter-clockwise
        // seen from outside (from +n).
        let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let u = normalise(cross(a, n));
        let v = cross(n, u);
        let mut ring: Vec<(f64, [f64; 3])> = on
            .iter()
            .map(|p| {
                let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                (dot(d, v).atan2(dot(d, u)), *p)
            })
            .collect();
        ring.sort_by(|x, y| x.0.total_cmp(&y.0));
        ring.dedup_by(|x, y| (x.0 - y.0).abs() < 1e-12);
        for k in 1..ring.len().saturating_sub(1) {
            out.extend([ring[0].1, ring[k].1, ring[k + 1].1]);
        }
    }
    out
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn normalise(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// The ellipsoid as a unit sphere scaled to its diameters and turned to its principal axes;
/// `None` if a number is not finite.
fn ellipsoid_primitive(e: &Ellipsoid) -> Option<SpherePrimitive> {
    let (s, axes) = e.principal_axes();
    let c = e.center();
    if !(finite3(c) && finite3(s) && axes.iter().all(|a| finite3(*a))) {
        return None;
    }
    // The rotation whose columns are the axes (made right-handed), as a quaternion.
    let (x, y) = (axes[0], axes[1]);
    let z = cross(x, y);
    let q = quaternion([[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]);
    Some(SpherePrimitive {
        pose: Some(Pose { position: Some(Vector3 { x: c[0], y: c[1], z: c[2] }), orientation: Some(q) }),
        size: Some(Vector3 { x: 2.0 * s[0], y: 2.0 * s[1], z: 2.0 * s[2] }),
        color: Some(FUNNEL),
    })
}

/// The unit quaternion of a rotation matrix (Shepperd's method: the largest of the four
/// candidates for a stable division).
fn quaternion(m: [[f64; 3]; 3]) -> Quaternion {
    let tr = m[0][0] + m[1][1] + m[2][2];
    let (w, x, y, z) = if tr > 0.0 {
        let s = 2.0 * (1.0 + tr).sqrt();
        (0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        let s = 2.0 * (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt();
        ((m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s)
    } else if m[1][1] > m[2][2] {
        let s = 2.0 * (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt();
        ((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s)
    } else {
        let s = 2.0 * (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt();
        ((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s)
    };
    let n = (w * w + x * x + y * y + z * z).sqrt();
    Quaternion { x: x / n, y: y / n, z: z / n, w: w / n }
}

/// Writes the SVG of the view at `path`, atomically.
pub fn write_spatial_svg(view: &SpatialView, path: &Path) -> std::io::Result<()> {
    write_atomic(path, spatial_svg(view).as_bytes())
}

/// Size of each view's longer side, in SVG user units.
const VIEW_PX: f64 = 720.0;

/// The view as an SVG: the top view (`x`, `y`) beside the side view (`x`, `z`), to one scale.
pub fn spatial_svg(view: &SpatialView) -> String {
    // An axis of the workspace that is not a finite, non-empty interval is drawn as [0, 1], so
    // every coordinate below is finite.
    let mut w = view.scene.workspace;
    for i in 0..3 {
        if !(w[i].is_finite() && w[i + 3].is_finite() && w[i] < w[i + 3] && (w[i + 3] - w[i]).is_finite()) {
            (w[i], w[i + 3]) = (0.0, 1.0);
        }
    }
    let span = |i: usize| w[i + 3] - w[i];
    let scale = VIEW_PX / span(0).max(span(1)).max(span(2));
    let pad = 20.0;
    let (top_w, top_h) = (span(0) * scale, span(1) * scale);
    let side_h = span(2) * scale;
    let width = 2.0 * top_w + 3.0 * pad;
    let height = top_h.max(side_h) + 2.0 * pad + 20.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    // (the plane's two coordinates, the panel's left edge, its title)
    for (k, (axes, left, title)) in
        [([0usize, 1usize], pad, "top view (x, y)"), ([0, 2], 2.0 * pad + top_w, "side view (x, z)")]
            .into_iter()
            .enumerate()
    {
        let panel_h = if k == 0 { top_h } else { side_h };
        let (i, j) = (axes[0], axes[1]);
        // World (a, b) in the panel: a across from the workspace's lower bound, b up.
        let px = |a: f64, b: f64| (left + (a - w[i]) * scale, pad + 20.0 + panel_h - (b - w[j]) * scale);
        let _ = writeln!(s, r##"<text x="{left:.1}" y="{:.1}" fill="#333">{title}</text>"##, pad + 12.0);
        let (x0, y0) = px(w[i], w[j + 3]);
        let _ = writeln!(
            s,
            r##"<rect x="{x0:.2}" y="{y0:.2}" width="{:.2}" height="{panel_h:.2}" fill="none" stroke="#333" stroke-width="1.5"/>"##,
            span(i) * scale
        );
        // From the side, poles from floor to ceiling overlap: translucent fills show how dense
        // the forest is at each x. The goal is drawn last, over the obstacles.
        let solid = if k == 0 { "1" } else { "0.25" };
        let mut shapes: Vec<(&Shape3, (&str, &str))> = Vec::new();
        for o in &view.scene.obstacles {
            shapes.push((&o.shape, if o.time_window.is_some() { ("#9e806b", "0.6") } else { ("#9e9e9e", solid) }));
        }
        shapes.push((&view.scene.goal, ("#2e7d32", "0.35")));
        for (shape, (fill, opacity)) in shapes {
            for poly in projection(shape, i, j) {
                let pts: Vec<String> = poly
                    .iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                    .map(|p| {
                        let (x, y) = px(p[0], p[1]);
                        format!("{x:.2},{y:.2}")
                    })
                    .collect();
                if pts.len() >= 3 {
                    let _ =
                        writeln!(s, r#"<polygon points="{}" fill="{fill}" fill-opacity="{opacity}"/>"#, pts.join(" "));
                }
            }
        }
        // The tube's sections (spaced by a semi-axis): every sample's would overlap into one
        // opaque band, and weigh a megabyte for a long plan.
        let drawn: Vec<&Ellipsoid> = view.sections.iter().map(|(_, e)| e).collect();
        for e in tube_sections(&drawn) {
            let c = e.center();
            let sh = e.shape();
            let Some(el) = crate::collision::Ellipse::new([c[i], c[j]], [[sh[i][i], sh[i][j]], [sh[j][i], sh[j][j]]])
            else {
                continue;
            };
            let (a, b) = el.semi_axes();
            let angle = super::major_axis_angle(&el);
            let (x, y) = px(c[i], c[j]);
            let _ = writeln!(
                s,
                r##"<ellipse cx="{x:.2}" cy="{y:.2}" rx="{:.2}" ry="{:.2}" transform="rotate({:.3} {x:.2} {y:.2})" fill="#1e88e5" fill-opacity="0.12" stroke="#1e88e5" stroke-opacity="0.5" stroke-width="0.6"/>"##,
                a * scale,
                b * scale,
                -angle.to_degrees()
            );
        }
        let pts: Vec<String> = view
            .reference
            .iter()
            .filter(|(_, p)| finite3(*p))
            .map(|(_, p)| {
                let (x, y) = px(p[i], p[j]);
                format!("{x:.2},{y:.2}")
            })
            .collect();
        if pts.len() >= 2 {
            let _ = writeln!(
                s,
                r##"<polyline points="{}" fill="none" stroke="#212121" stroke-width="1.5"/>"##,
                pts.join(" ")
            );
        }
        let st = &view.scene.start;
        if st.len() >= 3 && finite3([st[0], st[1], st[2]]) {
            let (x, y) = px(st[i], st[j]);
            let _ = writeln!(s, r##"<circle cx="{x:.2}" cy="{y:.2}" r="4" fill="#d32f2f"/>"##);
        }
    }
    s.push_str("</svg>\n");
    s
}

/// The shape's projection onto coordinates `(i, j)` as polygons (a disc as a 48-gon).
fn projection(shape: &Shape3, i: usize, j: usize) -> Vec<Vec<[f64; 2]>> {
    let disc = |c: [f64; 2], r: f64| -> Vec<[f64; 2]> {
        (0..48)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 48.0;
                [c[0] + r * a.cos(), c[1] + r * a.sin()]
            })
            .collect()
    };
    let rect = |a0: f64, b0: f64, a1: f64, b1: f64| vec![[a0, b0], [a1, b0], [a1, b1], [a0, b1]];
    match shape {
        Shape3::Box(b) => vec![rect(b[i], b[j], b[i + 3], b[j + 3])],
        Shape3::Sphere { center, radius } => vec![disc([center[i], center[j]], *radius)],
        Shape3::Cylinder { center, radius, z } => {
            if j == 1 {
                vec![disc([center[0], center[1]], *radius)]
            } else {
                vec![rect(center[i] - radius, z[0], center[i] + radius, z[1])]
            }
        }
        Shape3::Convex(points) => vec![hull2(points.iter().map(|p| [p[i], p[j]]).collect())],
    }
}

/// The convex hull of planar points, counter-clockwise (Andrew's monotone chain).
fn hull2(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.retain(|q| q[0].is_finite() && q[1].is_finite());
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let turn = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while h.len() >= start + 2 && turn(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{AnyScene, Obstacle3};
    use foxglove::Decode;

    fn forest() -> SpatialScene {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/scenes/robots/quadrotor_forest3d.json");
        match AnyScene::from_json(&std::fs::read_to_string(path).unwrap()).unwrap() {
            AnyScene::Spatial(s) => s,
            AnyScene::Planar(_) => panic!("a 3D scene"),
        }
    }

    fn updates(bytes: &[u8], topic: &str) -> Vec<SceneUpdate> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.topic == topic)
            .map(|m| SceneUpdate::decode(&m.data[..]).unwrap())
            .collect()
    }

    #[test]
    fn the_forest_logs_every_obstacle_as_its_primitive() {
        let mut scene = forest();
        // A hull and a windowed sphere besides the forest's boxes, cylinders and spheres.
        scene.obstacles.push(Obstacle3 {
            shape: Shape3::Convex(vec![[30.0, 5.0, 1.0], [31.0, 5.0, 1.0], [30.0, 6.0, 1.0], [30.0, 5.0, 2.0]]),
            time_window: None,
        });
        scene.obstacles.push(Obstacle3 {
            shape: Shape3::Sphere { center: [10.0, 0.0, 3.0], radius: 0.5 },
            time_window: Some([1.0, 2.0]),
        });
        let sec = Ellipsoid::new([3.0, 0.0, 2.0], [[0.09, 0.01, 0.0], [0.01, 0.04, 0.0], [0.0, 0.0, 0.01]]).unwrap();
        let view = SpatialView {
            scene: &scene,
            reference: vec![(0.0, [2.0, 0.0, 2.0]), (0.5, [3.0, 0.0, 2.0]), (1.0, [4.0, 0.5, 2.5])],
            sections: vec![(0.5, sec)],
            yaw: vec![],
        };
        let bytes = record(&events(&view)).unwrap();
        let obstacles = updates(&bytes, super::super::mcap::TOPIC_OBSTACLES);
        let first = &obstacles[0];
        let kind = |e: &SceneEntity| e.metadata.iter().find(|kv| kv.key == "kind").map(|kv| kv.value.clone()).unwrap();
        let count = |k: &str| first.entities.iter().filter(|e| kind(e) == k && e.id.starts_with("obstacle/")).count();
        let n_cyl = scene.obstacles.iter().filter(|o| matches!(o.shape, Shape3::Cylinder { .. })).count();
        assert_eq!(count("cylinder"), n_cyl);
        assert_eq!(count("box"), 4);
        assert_eq!(count("sphere"), 8, "the windowed sphere comes later");
        assert_eq!(count("convex"), 1);
        let hull = first.entities.iter().find(|e| kind(e) == "convex").unwrap();
        assert_eq!(hull.triangles[0].points.len(), 4 * 3, "a tetrahedron's four facets");
        assert!(first.entities.iter().any(|e| e.id == "workspace" && e.lines[0].points.len() == 24));
        assert!(first.entities.iter().any(|e| e.id == "goal"));
        // The windowed sphere: added at 1 s, deleted at 2 s.
        assert_eq!(obstacles.len(), 3);
        assert_eq!(obstacles[2].deletions.len(), 1);
        // The reference and the funnel.
        let r = updates(&bytes, super::super::mcap::TOPIC_REFERENCE);
        assert_eq!(r[0].entities[0].lines[0].points.len(), 3);
        let f = updates(&bytes, super::super::mcap::TOPIC_FUNNEL);
        let sphere = &f[0].entities[0].spheres[0];
        let size = sphere.size.as_ref().unwrap();
        let (semi, _) = sec.principal_axes();
        assert!((size.x - 2.0 * semi[0]).abs() < 1e-12 && (size.z - 2.0 * semi[2]).abs() < 1e-12);
    }

    #[test]
    fn the_ellipsoids_orientation_maps_the_unit_axes_onto_its_principal_axes() {
        // A quaternion q turns e_k onto axis k: check by rotating with q.
        let e = Ellipsoid::new([0.0; 3], [[2.0, 0.7, 0.3], [0.7, 1.0, -0.2], [0.3, -0.2, 0.5]]).unwrap();
        let p = ellipsoid_primitive(&e).unwrap();
        let q = p.pose.unwrap().orientation.unwrap();
        let rot = |v: [f64; 3]| {
            // v' = v + 2w (u × v) + 2 u × (u × v), u = (x, y, z)
            let u = [q.x, q.y, q.z];
            let t = cross(u, v);
            let t2 = cross(u, t);
            [
                v[0] + 2.0 * q.w * t[0] + 2.0 * t2[0],
                v[1] + 2.0 * q.w * t[1] + 2.0 * t2[1],
                v[2] + 2.0 * q.w * t[2] + 2.0 * t2[2],
            ]
        };
        let (_, axes) = e.principal_axes();
        for (k, unit) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].into_iter().enumerate() {
            let r = rot(unit);
            assert!((dot(r, axes[k]).abs() - 1.0).abs() < 1e-9, "axis {k}: {r:?} vs {:?}", axes[k]);
        }
    }

    #[test]
    fn the_svg_has_both_views_and_survives_non_finite_input() {
        let scene = forest();
        let sec = Ellipsoid::ball([3.0, 0.0, 2.0], 0.3).unwrap();
        let view = SpatialView {
            scene: &scene,
            reference: vec![(0.0, [2.0, 0.0, 2.0]), (1.0, [f64::NAN, 0.0, 2.0]), (2.0, [4.0, 0.0, 2.0])],
            sections: vec![(0.5, sec)],
            yaw: vec![],
        };
        let svg = spatial_svg(&view);
        assert!(svg.contains("top view (x, y)") && svg.contains("side view (x, z)"));
        // Every obstacle and the goal in both views.
        assert_eq!(svg.matches("<polygon").count(), 2 * (scene.obstacles.len() + 1));
        assert_eq!(svg.matches("<ellipse").count(), 2);
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn the_projection_of_an_ellipsoid_is_its_shape_block() {
        // Support function of the 3D ellipsoid along (u, 0) equals the 2D ellipse's along u.
        let e = Ellipsoid::new([0.0; 3], [[2.0, 0.7, 0.3], [0.7, 1.0, -0.2], [0.3, -0.2, 0.5]]).unwrap();
        let s = e.shape();
        for k in 0..16 {
            let a = k as f64 * 0.4;
            let u = [a.cos(), 0.0, a.sin()];
            // Brute force: max over points of the ellipsoid's boundary of u·y.
            let (semi, axes) = e.principal_axes();
            let mut best = f64::MIN;
            for p in 0..200 {
                for q in 0..100 {
                    let (th, ph) = (p as f64 * std::f64::consts::TAU / 200.0, q as f64 * std::f64::consts::PI / 99.0);
                    let w = [semi[0] * ph.sin() * th.cos(), semi[1] * ph.sin() * th.sin(), semi[2] * ph.cos()];
                    let y = [0, 1, 2].map(|r| axes[0][r] * w[0] + axes[1][r] * w[1] + axes[2][r] * w[2]);
                    best = best.max(dot(u, y));
                }
            }
            let block = (u[0] * u[0] * s[0][0] + 2.0 * u[0] * u[2] * s[0][2] + u[2] * u[2] * s[2][2]).sqrt();
            assert!((best - block).abs() < 2e-3 * block, "{best} vs {block}");
        }
    }
}
