//! A plan as an MCAP file with Foxglove's schemas, for Foxglove's 3D panel and for scripts.
//!
//! Topics (frame id `world` everywhere; message time is plan time, `t · 1e9` ns, so a plan
//! starts at the epoch):
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | [`TOPIC_OBSTACLES`] | `foxglove.SceneUpdate` | one at 0 with the workspace outline, the goal, the scene's waypoints and every permanent obstacle; for each time-windowed obstacle one adding it at the window's start and one deleting it at its end |
//! | [`TOPIC_REFERENCE`] | `foxglove.SceneUpdate` | one at 0: the reference path as a line strip |
//! | [`TOPIC_FUNNEL`] | `foxglove.SceneUpdate` | one per cross-section at its time: entity `funnel` (replaced each time) with the ellipse as a flat sphere and a small sphere at the reference position |
//! | [`TOPIC_VEHICLE`] | `foxglove.SceneUpdate` | plans in space only ([`super::spatial`]): one per reference sample, entity `vehicle` |
//! | [`TOPIC_RUNS`] | `foxglove.SceneUpdate` | only if there are runs: one at 0 with every run as a line strip |
//! | [`TOPIC_STATS`] | `funnelgen.PlanStats` (JSON schema), encoding `json` | one at 0 with the plan's numbers |
//!
//! Entities: `workspace`, `goal`, `waypoint/<i>`, `obstacle/<i>` (`i` the index in the scene) on
//! the obstacles topic; `reference`; `funnel`; `run/<k>`. Each entity's `metadata` says what it
//! is (`kind`, and `time_window` for windowed obstacles).
//!
//! The file is built in memory and then written atomically (temporary file, sync, rename), so
//! every I/O error is reported — the SDK's sinks drop errors raised while logging — and a
//! failed write leaves an existing file as it was. Chunks are uncompressed, so any MCAP reader
//! opens the file without a compression library. The content is deterministic: the same view
//! gives the same bytes (the header names the SDK's version, nothing records the wall clock).
//!
//! Non-finite input never panics: a cross-section with a non-finite time or semi-axis, a shape
//! with a non-finite number and a non-finite point of a line are left out; a time-windowed
//! obstacle whose window start is not finite appears at 0, one whose end is not finite is never
//! deleted. JSON numbers that are not finite are written as `null`.

use super::{finite2, section_geometry, write_atomic, PlanView};
use crate::scene::Shape;
use foxglove::messages::{
    line_primitive, scene_entity_deletion, Color, CubePrimitive, CylinderPrimitive, KeyValuePair, LinePrimitive,
    Point3, Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive, Timestamp,
    TriangleListPrimitive, Vector3,
};
use foxglove::{Channel, Context, McapWriteOptions, PartialMetadata, Schema};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The obstacles, the goal and the workspace outline.
pub const TOPIC_OBSTACLES: &str = "/scene/obstacles";
/// The reference path.
pub const TOPIC_REFERENCE: &str = "/plan/reference";
/// The funnel cross-section over time.
pub const TOPIC_FUNNEL: &str = "/plan/funnel";
/// The vehicle moving along the reference (plans in space, [`super::spatial`]).
pub const TOPIC_VEHICLE: &str = "/plan/vehicle";
/// The closed-loop runs.
pub const TOPIC_RUNS: &str = "/plan/runs";
/// The plan's numbers as JSON.
pub const TOPIC_STATS: &str = "/plan/stats";
/// The frame every entity is in.
pub const FRAME: &str = "world";
/// The name of the JSON schema of [`TOPIC_STATS`].
pub const STATS_SCHEMA: &str = "funnelgen.PlanStats";

/// Writing an MCAP file failed. The file at the path, if any, is as it was before.
#[derive(Debug, Error)]
pub enum ExportError {
    /// Writing the temporary file or renaming it over the target failed.
    #[error("cannot write the MCAP file {}: {cause}", path.display())]
    Io {
        /// The target path.
        path: PathBuf,
        /// The I/O error.
        cause: std::io::Error,
    },
    /// The Foxglove SDK failed to assemble the recording in memory.
    #[error("cannot encode the MCAP file {}: {cause}", path.display())]
    Encode {
        /// The target path.
        path: PathBuf,
        /// The SDK's error.
        cause: foxglove::FoxgloveError,
    },
}

/// Writes the view as an MCAP file at `path`, atomically; see the module documentation for the
/// topics and entities.
pub fn write_mcap(view: &PlanView, path: &Path) -> Result<(), ExportError> {
    let bytes = mcap_bytes(view).map_err(|cause| ExportError::Encode { path: path.to_path_buf(), cause })?;
    write_atomic(path, &bytes).map_err(|cause| ExportError::Io { path: path.to_path_buf(), cause })
}

/// One message to log: a scene update on one of the scene topics, or the stats.
pub(super) enum Payload {
    Scene(SceneTopic, SceneUpdate),
    Stats(Vec<u8>),
}

/// The scene-update topics.
#[derive(Clone, Copy)]
pub(super) enum SceneTopic {
    Obstacles,
    Reference,
    Funnel,
    Runs,
    Vehicle,
}

/// The recording as bytes.
fn mcap_bytes(view: &PlanView) -> Result<Vec<u8>, foxglove::FoxgloveError> {
    record(&events(view))
}

/// The recording of `events` (in time order) as bytes: the one place that sets up the
/// channels and the writer, for plans in the plane and views in space
/// ([`super::spatial`]) alike.
pub(super) fn record(events: &[(u64, Payload)]) -> Result<Vec<u8>, foxglove::FoxgloveError> {
    // A context of our own: nothing else logs into this recording, and concurrent exports do
    // not share channels.
    let ctx = Context::new();
    // Uncompressed whatever features other crates enable on `mcap`, so the bytes are the same
    // in every build and any reader opens them.
    let options = McapWriteOptions::new().compression(None);
    let writer = ctx.mcap_writer_with_options(options).create(std::io::Cursor::new(Vec::new()))?;
    // Channels before the first message; the sink writes a channel's record on its first
    // message, so a channel without messages (no runs) does not appear in the file.
    let obstacles: Channel<SceneUpdate> = ctx.channel_builder(TOPIC_OBSTACLES).build();
    let reference: Channel<SceneUpdate> = ctx.channel_builder(TOPIC_REFERENCE).build();
    let funnel: Channel<SceneUpdate> = ctx.channel_builder(TOPIC_FUNNEL).build();
    let runs: Channel<SceneUpdate> = ctx.channel_builder(TOPIC_RUNS).build();
    let vehicle: Channel<SceneUpdate> = ctx.channel_builder(TOPIC_VEHICLE).build();
    let stats = ctx
        .channel_builder(TOPIC_STATS)
        .message_encoding("json")
        .schema(Schema::new(STATS_SCHEMA, "jsonschema", stats_schema()))
        .build_raw()?;
    for (t, payload) in events {
        match payload {
            Payload::Scene(topic, msg) => {
                let ch = match topic {
                    SceneTopic::Obstacles => &obstacles,
                    SceneTopic::Reference => &reference,
                    SceneTopic::Funnel => &funnel,
                    SceneTopic::Runs => &runs,
                    SceneTopic::Vehicle => &vehicle,
                };
                ch.log_with_time(msg, *t);
            }
            Payload::Stats(bytes) => stats.log_with_meta(bytes, PartialMetadata::with_log_time(*t)),
        }
    }
    Ok(writer.close()?.into_inner())
}

/// Every message in time order (stable: messages at the same time keep the order they are
/// made in, so the file's layout is deterministic).
fn events(view: &PlanView) -> Vec<(u64, Payload)> {
    let g = Geometry::of(view);
    let mut ev: Vec<(u64, Payload)> = Vec::new();
    let scene = &view.plan.scene;

    // The static scene.
    let mut entities = Vec::new();
    if let Some(outline) = box_outline(scene.workspace) {
        let mut e = entity("workspace", 0, "workspace");
        e.lines.push(line(line_primitive::Type::LineLoop, &outline, g.line_z, WORKSPACE));
        entities.push(e);
    }
    if let Some(mut e) = shape_entity("goal", &scene.goal, 0, GOAL, g.flat) {
        e.metadata.push(kv("kind", "goal"));
        entities.push(e);
    }
    // Waypoints (position-plane scenes): discs of the reference marker's size.
    if scene.coords.is_none() {
        for (i, w) in scene.waypoints.iter().enumerate() {
            let Some(&[x, y]) = w.get(..2).and_then(|p| <&[f64; 2]>::try_from(p).ok()) else { continue };
            let disc = Shape::Disc { center: [x, y], radius: 0.5 * g.marker };
            if let Some(mut e) = shape_entity(&format!("waypoint/{i}"), &disc, 0, REFERENCE, g.flat) {
                e.metadata.push(kv("kind", "waypoint"));
                entities.push(e);
            }
        }
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        if o.time_window.is_none() {
            if let Some(e) = shape_entity(&format!("obstacle/{i}"), &o.shape, 0, OBSTACLE, g.height) {
                entities.push(e);
            }
        }
    }
    ev.push((0, Payload::Scene(SceneTopic::Obstacles, SceneUpdate { deletions: vec![], entities })));

    // Time-windowed obstacles: added at the window's start, deleted at its end.
    for (i, o) in scene.obstacles.iter().enumerate() {
        let Some(w) = o.time_window else { continue };
        ev.extend(windowed(&format!("obstacle/{i}"), w, |id, start| {
            shape_entity(id, &o.shape, start, TIMED_OBSTACLE, g.height)
        }));
    }

    // The reference path.
    let mut e = entity("reference", 0, "reference");
    for part in finite_runs(view.reference.iter().map(|&(_, p)| p)) {
        e.lines.push(line(line_primitive::Type::LineStrip, &part, g.line_z, REFERENCE));
    }
    ev.push((0, Payload::Scene(SceneTopic::Reference, SceneUpdate { deletions: vec![], entities: vec![e] })));

    // The runs.
    if !view.runs.is_empty() {
        let entities = view
            .runs
            .iter()
            .enumerate()
            .map(|(k, run)| {
                let mut e = entity(&format!("run/{k}"), 0, "run");
                for part in finite_runs(run.iter().map(|&(_, p)| p)) {
                    e.lines.push(line(line_primitive::Type::LineStrip, &part, g.line_z, RUN));
                }
                e
            })
            .collect();
        ev.push((0, Payload::Scene(SceneTopic::Runs, SceneUpdate { deletions: vec![], entities })));
    }

    ev.push((0, Payload::Stats(stats_json(view))));

    // The funnel, one cross-section per message; the entity keeps its id so each replaces the
    // one before.
    let reference: Vec<(f64, [f64; 2])> =
        view.reference.iter().copied().filter(|&(t, p)| t.is_finite() && finite2(p)).collect();
    for &(t, ell) in &view.sections {
        if !t.is_finite() {
            continue;
        }
        let Some((a, b, theta)) = section_geometry(&ell) else { continue };
        let ns = nanos(t);
        let c = ell.center();
        let mut e = entity("funnel", ns, "funnel cross-section");
        e.metadata.push(kv("t", &format!("{t}")));
        e.metadata.push(kv("semi_axes", &format!("[{a}, {b}]")));
        e.spheres.push(SpherePrimitive {
            pose: Some(pose(c[0], c[1], 0.5 * g.flat, theta)),
            size: Some(Vector3 { x: 2.0 * a, y: 2.0 * b, z: g.flat }),
            color: Some(FUNNEL),
        });
        let r = reference_at(&reference, t).unwrap_or(c);
        e.spheres.push(SpherePrimitive {
            pose: Some(pose(r[0], r[1], g.line_z, 0.0)),
            size: Some(Vector3 { x: g.marker, y: g.marker, z: g.marker }),
            color: Some(REFERENCE),
        });
        ev.push((ns, Payload::Scene(SceneTopic::Funnel, SceneUpdate { deletions: vec![], entities: vec![e] })));
    }

    ev.sort_by_key(|(t, _)| *t);
    ev
}

/// The messages of an obstacle present during the window `w`: the entity `make(id, start)`
/// gives, with the window in its metadata, added at the window's start (0 if it is not a
/// number) and deleted at its end (never, if the end is not finite); none if `make` gives none.
pub(super) fn windowed(
    id: &str,
    w: [f64; 2],
    make: impl FnOnce(&str, u64) -> Option<SceneEntity>,
) -> Vec<(u64, Payload)> {
    let start = if w[0].is_nan() { 0 } else { nanos(w[0]) };
    let Some(mut e) = make(id, start) else { return Vec::new() };
    e.metadata.push(kv("time_window", &format!("[{}, {}]", w[0], w[1])));
    let mut ev =
        vec![(start, Payload::Scene(SceneTopic::Obstacles, SceneUpdate { deletions: vec![], entities: vec![e] }))];
    if w[1].is_finite() {
        // A deletion removes only entities stamped strictly earlier, so it must come later
        // than the addition even for an empty window.
        let end = nanos(w[1]).max(start.saturating_add(1));
        let deletion = SceneEntityDeletion {
            timestamp: Some(timestamp(end)),
            r#type: scene_entity_deletion::Type::MatchingId as i32,
            id: id.to_string(),
        };
        ev.push((
            end,
            Payload::Scene(SceneTopic::Obstacles, SceneUpdate { deletions: vec![deletion], entities: vec![] }),
        ));
    }
    ev
}

/// Sizes relative to the workspace, so a scene of any scale looks alike.
struct Geometry {
    /// Height of the obstacles' prisms.
    height: f64,
    /// Thickness of the flat things (goal, cross-sections).
    flat: f64,
    /// Height of lines above the ground, above the flat things so they are not hidden.
    line_z: f64,
    /// Diameter of the reference marker.
    marker: f64,
}

impl Geometry {
    fn of(view: &PlanView) -> Self {
        let w = view.plan.scene.workspace;
        let span = (w[2] - w[0]).abs().max((w[3] - w[1]).abs());
        let span = if span.is_finite() && span > 0.0 { span } else { 1.0 };
        Self { height: 0.04 * span, flat: 0.002 * span, line_z: 0.005 * span, marker: 0.012 * span }
    }
}

// Colours as in the SVG figure.
pub(super) const OBSTACLE: Color = Color { r: 0.62, g: 0.62, b: 0.62, a: 1.0 };
pub(super) const TIMED_OBSTACLE: Color = Color { r: 0.62, g: 0.5, b: 0.42, a: 0.6 };
pub(super) const GOAL: Color = Color { r: 0.18, g: 0.49, b: 0.2, a: 0.35 };
pub(super) const WORKSPACE: Color = Color { r: 0.2, g: 0.2, b: 0.2, a: 1.0 };
pub(super) const FUNNEL: Color = Color { r: 0.12, g: 0.53, b: 0.9, a: 0.35 };
pub(super) const REFERENCE: Color = Color { r: 0.13, g: 0.13, b: 0.13, a: 1.0 };
const RUN: Color = Color { r: 0.98, g: 0.55, b: 0.0, a: 0.9 };

/// Plan time in nanoseconds, clamped to what a Foxglove timestamp holds (0 to about 136
/// years); a NaN gives 0.
pub(super) fn nanos(t: f64) -> u64 {
    let max = f64::from(u32::MAX);
    // `as` saturates and maps NaN to 0; the clamp keeps `timestamp` in range.
    (t.clamp(0.0, max) * 1e9).round() as u64
}

/// A Foxglove timestamp from nanoseconds.
pub(super) fn timestamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    // The remainder is below 1e9, so the constructor cannot carry and cannot panic.
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

/// An empty entity in the world frame, stamped `ns`, with `kind` in its metadata.
pub(super) fn entity(id: &str, ns: u64, kind: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(ns)),
        frame_id: FRAME.into(),
        id: id.into(),
        metadata: vec![kv("kind", kind)],
        ..Default::default()
    }
}

pub(super) fn kv(key: &str, value: &str) -> KeyValuePair {
    KeyValuePair { key: key.into(), value: value.into() }
}

/// A pose at `(x, y, z)` turned by `yaw` about z.
pub(super) fn pose(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    let h = 0.5 * yaw;
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: h.sin(), w: h.cos() }),
    }
}

/// A line through `points` at height `z`, 2 px wide on screen.
fn line(kind: line_primitive::Type, points: &[[f64; 2]], z: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
        thickness: 2.0,
        scale_invariant: true,
        points: points.iter().map(|p| Point3 { x: p[0], y: p[1], z }).collect(),
        color: Some(color),
        ..Default::default()
    }
}

/// The maximal runs of at least two finite points: a non-finite point breaks a line.
fn finite_runs(points: impl Iterator<Item = [f64; 2]>) -> Vec<Vec<[f64; 2]>> {
    let mut out = Vec::new();
    let mut cur: Vec<[f64; 2]> = Vec::new();
    for p in points {
        if finite2(p) {
            cur.push(p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    out.push(cur);
    out.retain(|r| r.len() >= 2);
    out
}

/// The corners of a box `[xmin, ymin, xmax, ymax]` counter-clockwise, `None` if a number is
/// not finite or the box is empty.
fn box_outline(b: [f64; 4]) -> Option<Vec<[f64; 2]>> {
    let (x0, y0, x1, y1) = (b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3]));
    ([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1)
        .then(|| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

/// A shape as an entity of height `h` standing on the ground: a box as a cube, a disc as a
/// cylinder, a polygon as a prism of triangles with its top outlined. `None` if the shape has a
/// non-finite number or no area.
fn shape_entity(id: &str, shape: &Shape, ns: u64, color: Color, h: f64) -> Option<SceneEntity> {
    let mut e = entity(id, ns, "");
    e.metadata.clear();
    match shape {
        Shape::Box(b) => {
            let c = box_outline(*b)?;
            let (x0, y0, x1, y1) = (c[0][0], c[0][1], c[2][0], c[2][1]);
            e.metadata.push(kv("kind", "box"));
            e.cubes.push(CubePrimitive {
                pose: Some(pose(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * h, 0.0)),
                size: Some(Vector3 { x: x1 - x0, y: y1 - y0, z: h }),
                color: Some(color),
            });
        }
        Shape::Disc { center, radius } => {
            if !(finite2(*center) && radius.is_finite() && *radius > 0.0) {
                return None;
            }
            e.metadata.push(kv("kind", "disc"));
            e.cylinders.push(CylinderPrimitive {
                pose: Some(pose(center[0], center[1], 0.5 * h, 0.0)),
                size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: h }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(color),
            });
        }
        Shape::Polygon(v) => {
            if v.len() < 3 || !v.iter().all(|&p| finite2(p)) {
                return None;
            }
            e.metadata.push(kv("kind", "polygon"));
            let p3 = |p: [f64; 2], z: f64| Point3 { x: p[0], y: p[1], z };
            let mut tri = Vec::with_capacity(9 * v.len());
            // The top as a fan (the scene's polygons are convex) …
            for k in 1..v.len() - 1 {
                tri.extend([p3(v[0], h), p3(v[k], h), p3(v[k + 1], h)]);
            }
            // … and the walls, two triangles per edge, wound counter-clockwise seen from
            // outside for a counter-clockwise polygon.
            for k in 0..v.len() {
                let (a, b) = (v[k], v[(k + 1) % v.len()]);
                tri.extend([p3(a, 0.0), p3(b, 0.0), p3(b, h)]);
                tri.extend([p3(a, 0.0), p3(b, h), p3(a, h)]);
            }
            e.triangles.push(TriangleListPrimitive {
                pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
                points: tri,
                color: Some(color),
                ..Default::default()
            });
            e.lines.push(line(line_primitive::Type::LineLoop, v, h, WORKSPACE));
        }
    }
    Some(e)
}

/// The reference position at time `t`, linear between samples and held beyond the ends;
/// `None` without samples. `reference` holds finite samples in time order.
fn reference_at(reference: &[(f64, [f64; 2])], t: f64) -> Option<[f64; 2]> {
    let i = reference.partition_point(|&(s, _)| s <= t);
    if i == 0 {
        return reference.first().map(|&(_, p)| p);
    }
    if i == reference.len() {
        return reference.last().map(|&(_, p)| p);
    }
    let ((t0, p0), (t1, p1)) = (reference[i - 1], reference[i]);
    let s = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 0.0 };
    Some([p0[0] + s * (p1[0] - p0[0]), p0[1] + s * (p1[1] - p0[1])])
}

/// The stats message: the plan's numbers, flat so that a plot panel can address each.
fn stats_json(view: &PlanView) -> Vec<u8> {
    let p = view.plan;
    let st = &p.stats;
    let msg = serde_json::json!({
        "format": p.format,
        "system": p.system,
        "duration": p.duration,
        "segments": p.segments.len(),
        "sections": view.sections.len(),
        "generators": p.generators.iter().map(|g| g.name.as_str()).collect::<Vec<_>>(),
        "seed": st.seed,
        "planning_ms": st.planning_ms,
        "nodes": st.nodes,
        "collision_checks": st.collision_checks,
        "iterations": st.iterations,
        "duration_before_shortcut": st.duration_before_shortcut,
        "planner": st.planner,
    });
    // Serialising a `Value` to a vector cannot fail.
    serde_json::to_vec(&msg).unwrap_or_default()
}

/// The JSON schema of the stats message.
fn stats_schema() -> Vec<u8> {
    let number = serde_json::json!({"type": ["number", "null"]});
    let count = serde_json::json!({"type": "integer", "minimum": 0});
    let schema = serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": STATS_SCHEMA,
        "description": "A funnelgen plan's numbers: what was planned and how it was found.",
        "type": "object",
        "properties": {
            "format": {"type": "string", "description": "The plan file's format tag."},
            "system": {"type": "string", "description": "The system's name."},
            "duration": number.clone(),
            "segments": count.clone(),
            "sections": count.clone(),
            "generators": {"type": "array", "items": {"type": "string"}, "description": "The generators' names, by index."},
            "seed": count.clone(),
            "planning_ms": number.clone(),
            "nodes": count.clone(),
            "collision_checks": count.clone(),
            "iterations": count,
            "duration_before_shortcut": number,
            "planner": {"type": "string"},
        },
    });
    serde_json::to_vec(&schema).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::test_support::{entries, plan, scratch_dir, view};
    use foxglove::Decode;
    use std::collections::BTreeMap;

    /// Per topic: (schema name, schema encoding, message encoding, [(log time, bytes)]).
    type Topics = BTreeMap<String, (String, String, String, Vec<(u64, Vec<u8>)>)>;

    fn read_back(bytes: &[u8]) -> Topics {
        let mut topics = Topics::new();
        for m in mcap::MessageStream::new(bytes).expect("an MCAP file") {
            let m = m.expect("a readable message");
            let schema = m.channel.schema.as_ref().expect("every channel has a schema");
            let entry = topics.entry(m.channel.topic.clone()).or_insert_with(|| {
                (schema.name.clone(), schema.encoding.clone(), m.channel.message_encoding.clone(), vec![])
            });
            entry.3.push((m.log_time, m.data.into_owned()));
        }
        topics
    }

    fn scene(bytes: &[u8]) -> SceneUpdate {
        SceneUpdate::decode(bytes).expect("a SceneUpdate")
    }

    #[test]
    fn mcap_has_the_topics_schemas_and_messages() {
        let p = plan();
        let v = view(&p);
        let dir = scratch_dir("mcap-ok");
        let path = dir.join("plan.mcap");
        write_mcap(&v, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(entries(&dir), ["plan.mcap"], "no temporary file is left");

        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
        assert_eq!(summary.channels.len(), 5);
        let topics = read_back(&bytes);
        let names: Vec<&str> = topics.keys().map(String::as_str).collect();
        assert_eq!(names, [TOPIC_FUNNEL, TOPIC_REFERENCE, TOPIC_RUNS, TOPIC_STATS, TOPIC_OBSTACLES]);
        for (topic, (schema, schema_enc, msg_enc, _)) in &topics {
            if topic == TOPIC_STATS {
                assert_eq!(
                    (schema.as_str(), schema_enc.as_str(), msg_enc.as_str()),
                    (STATS_SCHEMA, "jsonschema", "json")
                );
            } else {
                assert_eq!(
                    (schema.as_str(), schema_enc.as_str(), msg_enc.as_str()),
                    ("foxglove.SceneUpdate", "protobuf", "protobuf")
                );
            }
        }

        // Obstacles: the static scene at 0, the windowed disc added at 1 s and deleted at 3 s.
        let obstacles = &topics[TOPIC_OBSTACLES].3;
        assert_eq!(obstacles.iter().map(|m| m.0).collect::<Vec<_>>(), [0, 1_000_000_000, 3_000_000_000]);
        let first = scene(&obstacles[0].1);
        let ids: Vec<&str> = first.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["workspace", "goal", "obstacle/0", "obstacle/1"]);
        assert!(first.entities.iter().all(|e| e.frame_id == FRAME));
        assert_eq!(first.entities[2].cubes.len(), 1);
        assert_eq!(first.entities[3].triangles[0].points.len(), 3 * (1 + 2 * 3), "a triangle prism");
        let added = scene(&obstacles[1].1);
        assert_eq!(added.entities[0].id, "obstacle/2");
        assert_eq!(added.entities[0].cylinders.len(), 1);
        let deleted = scene(&obstacles[2].1);
        assert_eq!(deleted.deletions[0].id, "obstacle/2");
        assert!(deleted.entities.is_empty());

        // The reference and the runs as one line each.
        let reference = scene(&topics[TOPIC_REFERENCE].3[0].1);
        assert_eq!(reference.entities[0].lines[0].points.len(), v.reference.len());
        assert_eq!(topics[TOPIC_RUNS].3.len(), 1);
        assert_eq!(scene(&topics[TOPIC_RUNS].3[0].1).entities.len(), v.runs.len());

        // The funnel: one message per section, at its time, the ellipse rotated to its axis.
        let funnel = &topics[TOPIC_FUNNEL].3;
        assert_eq!(funnel.len(), v.sections.len());
        for ((ns, data), (t, ell)) in funnel.iter().zip(&v.sections) {
            assert_eq!(*ns, (t * 1e9).round() as u64);
            let e = &scene(data).entities[0];
            assert_eq!(e.id, "funnel");
            let s = e.spheres[0];
            let (a, b) = ell.semi_axes();
            let size = s.size.unwrap();
            assert!((size.x - 2.0 * a).abs() < 1e-12 && (size.y - 2.0 * b).abs() < 1e-12 && size.z > 0.0);
            let q = s.pose.unwrap().orientation.unwrap();
            let yaw = 2.0 * q.z.atan2(q.w);
            let want = crate::export::major_axis_angle(ell);
            assert!((yaw - want).abs() < 1e-12, "yaw {yaw} vs {want}");
            assert_eq!(e.spheres.len(), 2, "ellipse and reference marker");
        }

        // The stats.
        let stats = &topics[TOPIC_STATS].3;
        assert_eq!(stats.len(), 1);
        let json: serde_json::Value = serde_json::from_slice(&stats[0].1).unwrap();
        assert_eq!(json["system"], "bicycle");
        assert_eq!(json["nodes"], 42);
        assert_eq!(json["collision_checks"], 1234);
        assert_eq!(json["segments"], 1);
        assert_eq!(json["generators"], serde_json::json!([]));

        // Deterministic.
        assert_eq!(bytes, mcap_bytes(&v).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn no_runs_no_runs_topic_and_non_finite_input_is_left_out() {
        let mut p = plan();
        p.duration = f64::NAN;
        p.scene.obstacles[2].time_window = Some([f64::NAN, f64::INFINITY]);
        p.scene.obstacles[1].shape = Shape::Polygon(vec![[0.0, 0.0], [f64::NAN, 1.0], [1.0, 1.0]]);
        let mut v = view(&p);
        v.runs.clear();
        v.sections[1].0 = f64::NAN;
        v.reference.insert(1, (0.1, [f64::INFINITY, 0.0]));
        let topics = read_back(&mcap_bytes(&v).unwrap());
        assert!(!topics.contains_key(TOPIC_RUNS));
        assert_eq!(topics[TOPIC_FUNNEL].3.len(), v.sections.len() - 1);
        // The windowed disc appears at 0 and is never deleted; the broken polygon is left out.
        let obstacles = &topics[TOPIC_OBSTACLES].3;
        assert_eq!(obstacles.len(), 2);
        assert_eq!(scene(&obstacles[0].1).entities.len(), 3, "workspace, goal, box");
        let json: serde_json::Value = serde_json::from_slice(&topics[TOPIC_STATS].3[0].1).unwrap();
        assert!(json["duration"].is_null());
        // The reference line is split at the infinite point: two pieces, one of one point
        // (dropped), one of the rest.
        let reference = scene(&topics[TOPIC_REFERENCE].3[0].1);
        assert_eq!(reference.entities[0].lines.len(), 1);
        assert_eq!(reference.entities[0].lines[0].points.len(), v.reference.len() - 2);
    }

    #[test]
    fn waypoints_are_discs_on_the_obstacles_topic() {
        let mut p = plan();
        p.scene.waypoints = vec![vec![1.0, 2.0], vec![-2.0, 3.0, 0.5, 1.0], vec![f64::NAN, 0.0]];
        let topics = read_back(&mcap_bytes(&view(&p)).unwrap());
        let first = scene(&topics[TOPIC_OBSTACLES].3[0].1);
        let ids: Vec<&str> = first.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(
            ids,
            ["workspace", "goal", "waypoint/0", "waypoint/1", "obstacle/0", "obstacle/1"],
            "the NaN one left out"
        );
        let w = &first.entities[2];
        assert!(w.metadata.iter().any(|m| m.key == "kind" && m.value == "waypoint"));
        let c = w.cylinders[0].pose.as_ref().unwrap().position.as_ref().unwrap();
        assert_eq!((c.x, c.y), (1.0, 2.0));
    }

    #[test]
    fn export_error_goes_into_any_error_box() {
        // `anyhow`'s `?` and threads need this.
        fn send_sync<T: std::error::Error + Send + Sync + 'static>() {}
        send_sync::<ExportError>();
    }

    #[test]
    fn reference_is_interpolated_between_samples() {
        let r = [(0.0, [0.0, 0.0]), (1.0, [2.0, 4.0])];
        assert_eq!(reference_at(&r, 0.5), Some([1.0, 2.0]));
        assert_eq!(reference_at(&r, -1.0), Some([0.0, 0.0]));
        assert_eq!(reference_at(&r, 9.0), Some([2.0, 4.0]));
        assert_eq!(reference_at(&[], 0.0), None);
        assert_eq!(nanos(f64::NAN), 0);
        assert_eq!(nanos(-1.0), 0);
        assert_eq!(timestamp(nanos(f64::INFINITY)).sec(), u32::MAX);
    }

    #[test]
    fn a_failed_write_leaves_a_directory_target_untouched() {
        let dir = scratch_dir("mcap-dir");
        let target = dir.join("plan.mcap");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("inside"), "keep").unwrap();
        let p = plan();
        let err = write_mcap(&view(&p), &target).unwrap_err();
        assert!(matches!(&err, ExportError::Io { path, .. } if path == &target));
        let msg = err.to_string();
        assert!(msg.contains("plan.mcap") && msg.matches("plan.mcap").count() == 1, "{msg}");
        assert_eq!(std::fs::read_to_string(target.join("inside")).unwrap(), "keep");
        assert_eq!(entries(&dir), ["plan.mcap"], "the temporary file is removed");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_failed_write_leaves_the_target_in_a_read_only_folder_untouched() {
        let dir = scratch_dir("mcap-ro");
        let target = dir.join("plan.mcap");
        std::fs::write(&target, "old").unwrap();
        let p = plan();
        let v = view(&p);
        let outcome = crate::export::test_support::with_read_only_dir(&dir, || write_mcap(&v, &target));
        match outcome {
            Some(r) => assert!(matches!(r, Err(ExportError::Io { .. })), "writing into a read-only folder must fail"),
            None => eprintln!("the folder stays writable (running as root?): nothing to check"),
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(entries(&dir), ["plan.mcap"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Writes the test view to `$FUNNELGEN_MCAP_SAMPLE` (default: `funnelgen-sample.mcap` in
    /// the temporary folder) for `tests/python/test_mcap.py`. Ignored by default so that a test
    /// run leaves no files behind: `cargo test -p funnel-rrt -- --ignored write_sample_mcap`.
    #[test]
    #[ignore = "writes a sample file for the Python decoding test"]
    fn write_sample_mcap() {
        let path = std::env::var_os("FUNNELGEN_MCAP_SAMPLE")
            .map(PathBuf::from)
            .unwrap_or_else(|| std::env::temp_dir().join("funnelgen-sample.mcap"));
        let p = plan();
        write_mcap(&view(&p), &path).unwrap();
        eprintln!("wrote {}", path.display());
    }
}
