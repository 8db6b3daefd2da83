//! A plan as a self-contained SVG figure: the workspace, the obstacles, the goal, the planner's
//! tree, the funnel cross-sections along the reference, the reference itself, closed-loop runs,
//! the start, a legend and a caption with the plan's numbers.
//!
//! The drawing is in world units: the `viewBox` is the workspace plus margins, with the y axis
//! flipped (world y up, SVG y down) by negating every y coordinate rather than by a transform,
//! so text is not mirrored. One "pixel" is the world length that makes the workspace about
//! 760 px of the 800 px wide image; stroke widths, fonts and margins are multiples of it, so a
//! picture looks the same whatever the workspace's size.
//!
//! The output is deterministic (no time stamps, no hash-ordered data) and numbers carry at most
//! four decimals, so files stay small and diff well. Non-finite input never panics: a
//! non-finite point splits its polyline, a shape with a non-finite coordinate is left out, and
//! a workspace that is not a finite non-empty box is replaced by the bounding box of what is
//! drawn.

use super::{finite2, section_geometry, write_atomic, PlanView};
use crate::scene::{Obstacle, Shape};
use std::fmt::Write as _;
use std::path::Path;

/// Width of the image in px.
const WIDTH_PX: f64 = 800.0;
/// Margin on the left, right and top of the workspace frame, px.
const MARGIN_PX: f64 = 20.0;
/// Height of a legend row, px.
const LEGEND_ROW_PX: f64 = 18.0;
/// Width of a legend entry, px.
const LEGEND_COL_PX: f64 = 190.0;
/// Legend entries per row.
const LEGEND_PER_ROW: usize = 4;

// Colours, chosen to read in print and for the common colour-vision deficiencies (blue and
// orange are the distinguishable pair; grey and green carry no data that must be told apart).
const OBSTACLE_FILL: &str = "#9e9e9e";
const OBSTACLE_STROKE: &str = "#555555";
const GOAL: &str = "#2e7d32";
const FUNNEL_FILL: &str = "#1e88e5";
const FUNNEL_STROKE: &str = "#1565c0";
const REFERENCE: &str = "#212121";
const RUN: &str = "#fb8c00";
const TREE: &str = "#9e9e9e";
const TEXT: &str = "#333333";

/// The plan as an SVG document (UTF-8 text).
///
/// What is drawn, bottom to top: the workspace frame; the tree's edges as faint thin grey
/// lines; permanent obstacles filled grey; time-windowed obstacles lighter with a dashed
/// outline and a label `t ∈ [t0, t1] s`; the goal outlined green; the funnel cross-sections as
/// translucent blue ellipses (one `<ellipse>` each, rotated to the major axis, inside
/// `<g id="funnel">`); the closed-loop runs as thin orange lines; the reference as a solid dark
/// line; the start as a dot. Below the frame: a legend (only of what is present) and a caption
/// line with the system, the duration, the planning time, the nodes, the collision checks, the
/// iterations, the planner and the seed.
///
/// Never panics; see the module documentation for how non-finite numbers are handled.
pub fn plan_svg(view: &PlanView) -> String {
    let bounds = frame_bounds(view);
    let [x0, y0, x1, y1] = bounds;
    let (w, h) = (x1 - x0, y1 - y0);
    // World units per px: the workspace spans WIDTH_PX minus the side margins.
    let px = w / (WIDTH_PX - 2.0 * MARGIN_PX);
    let legend_entries = legend_entries(view);
    let legend_rows = legend_entries.len().div_ceil(LEGEND_PER_ROW);
    let bottom_px = MARGIN_PX + legend_rows as f64 * LEGEND_ROW_PX + 28.0;
    let vb = [x0 - MARGIN_PX * px, -y1 - MARGIN_PX * px, w + 2.0 * MARGIN_PX * px, h + (MARGIN_PX + bottom_px) * px];
    let height_px = (WIDTH_PX * vb[3] / vb[2]).round().clamp(1.0, 1e6);

    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="{} {} {} {}" font-family="sans-serif">"#,
        WIDTH_PX,
        height_px,
        n(vb[0]),
        n(vb[1]),
        n(vb[2]),
        n(vb[3])
    );
    let _ = writeln!(s, "<title>funnelgen plan: {}</title>", esc(&view.plan.system));
    let _ = writeln!(
        s,
        r#"<rect id="background" x="{}" y="{}" width="{}" height="{}" fill="white"/>"#,
        n(vb[0]),
        n(vb[1]),
        n(vb[2]),
        n(vb[3])
    );
    let _ = writeln!(
        s,
        r##"<rect id="workspace" x="{}" y="{}" width="{}" height="{}" fill="#fcfcfc" stroke="{TEXT}" stroke-width="{}"/>"##,
        n(x0),
        n(-y1),
        n(w),
        n(h),
        n(px)
    );

    // Everything in the scene is clipped to the workspace: an obstacle may extend past it (a
    // box to θ = −10 in a (t, θ) scene, a wall past the border).
    let _ = writeln!(
        s,
        r#"<clipPath id="workspace-clip"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
        n(x0),
        n(-y1),
        n(w),
        n(h)
    );
    let _ = writeln!(s, r#"<g id="scene" clip-path="url(#workspace-clip)">"#);
    // The tree, faint and underneath everything else.
    if !view.tree.is_empty() {
        let _ = writeln!(
            s,
            r#"<g id="tree" fill="none" stroke="{TREE}" stroke-opacity="0.6" stroke-width="{}">"#,
            n(0.5 * px)
        );
        for edge in &view.tree {
            polylines(&mut s, edge.iter().copied());
        }
        s.push_str("</g>\n");
    }

    // Obstacles: permanent ones solid, time-windowed ones lighter and dashed.
    let (timed, permanent): (Vec<&Obstacle>, Vec<&Obstacle>) =
        view.plan.scene.obstacles.iter().partition(|o| o.time_window.is_some());
    let _ =
        writeln!(s, r#"<g id="obstacles" fill="{OBSTACLE_FILL}" stroke="{OBSTACLE_STROKE}" stroke-width="{}">"#, n(px));
    for o in &permanent {
        shape(&mut s, &o.shape);
    }
    s.push_str("</g>\n");
    if !timed.is_empty() {
        let _ = writeln!(
            s,
            r#"<g id="timed-obstacles" fill="{OBSTACLE_FILL}" fill-opacity="0.4" stroke="{OBSTACLE_STROKE}" stroke-width="{}" stroke-dasharray="{} {}">"#,
            n(px),
            n(4.0 * px),
            n(3.0 * px)
        );
        for o in &timed {
            shape(&mut s, &o.shape);
        }
        s.push_str("</g>\n");
    }

    // The goal region.
    let _ =
        writeln!(s, r#"<g id="goal" fill="{GOAL}" fill-opacity="0.1" stroke="{GOAL}" stroke-width="{}">"#, n(1.5 * px));
    shape(&mut s, &view.plan.scene.goal);
    s.push_str("</g>\n");

    // The funnel's cross-sections.
    let _ = writeln!(
        s,
        r#"<g id="funnel" fill="{FUNNEL_FILL}" fill-opacity="0.12" stroke="{FUNNEL_STROKE}" stroke-opacity="0.45" stroke-width="{}">"#,
        n(0.5 * px)
    );
    for (_, e) in &view.sections {
        let Some((a, b, theta)) = section_geometry(e) else { continue };
        let c = e.center();
        let (cx, cy) = (n(c[0]), n(-c[1]));
        // World angle θ (counter-clockwise, y up) is −θ in SVG's y-down frame.
        let deg = -theta.to_degrees();
        if n(deg) == "0" {
            let _ = writeln!(s, r#"<ellipse cx="{cx}" cy="{cy}" rx="{}" ry="{}"/>"#, n(a), n(b));
        } else {
            let _ = writeln!(
                s,
                r#"<ellipse cx="{cx}" cy="{cy}" rx="{}" ry="{}" transform="rotate({} {cx} {cy})"/>"#,
                n(a),
                n(b),
                n(deg)
            );
        }
    }
    s.push_str("</g>\n");

    // Closed-loop runs, then the reference on top of them.
    if !view.runs.is_empty() {
        let _ = writeln!(
            s,
            r#"<g id="runs" fill="none" stroke="{RUN}" stroke-opacity="0.9" stroke-width="{}" stroke-linejoin="round">"#,
            n(px)
        );
        for run in &view.runs {
            polylines(&mut s, run.iter().map(|&(_, p)| p));
        }
        s.push_str("</g>\n");
    }
    let _ = writeln!(
        s,
        r#"<g id="reference" fill="none" stroke="{REFERENCE}" stroke-width="{}" stroke-linejoin="round" stroke-linecap="round">"#,
        n(2.0 * px)
    );
    polylines(&mut s, view.reference.iter().map(|&(_, p)| p));
    s.push_str("</g>\n");

    let waypoints = waypoint_positions(view);
    if !waypoints.is_empty() {
        let _ = writeln!(s, r#"<g id="waypoints" fill="white" stroke="{REFERENCE}" stroke-width="{}">"#, n(1.5 * px));
        for p in &waypoints {
            let _ = writeln!(s, r#"<circle cx="{}" cy="{}" r="{}"/>"#, n(p[0]), n(-p[1]), n(4.0 * px));
        }
        s.push_str("</g>\n");
    }

    if let Some(p) = start_position(view) {
        let _ = writeln!(
            s,
            r#"<circle id="start" cx="{}" cy="{}" r="{}" fill="{REFERENCE}" stroke="white" stroke-width="{}"/>"#,
            n(p[0]),
            n(-p[1]),
            n(4.0 * px),
            n(px)
        );
    }

    s.push_str("</g>\n");
    // Labels of the time windows, above each windowed obstacle.
    if !timed.is_empty() {
        let _ = writeln!(s, r#"<g id="labels" fill="{TEXT}" font-size="{}" text-anchor="middle">"#, n(10.0 * px));
        for o in &timed {
            let (Some(bb), Some(wnd)) = (shape_bbox(&o.shape), o.time_window) else { continue };
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}">t ∈ [{}, {}] s</text>"#,
                n(0.5 * (bb[0] + bb[2])),
                n(-bb[3] - 3.0 * px),
                short(wnd[0]),
                short(wnd[1])
            );
        }
        s.push_str("</g>\n");
    }

    // Legend and caption below the frame.
    let legend_y = -y0 + MARGIN_PX * px;
    let _ = writeln!(s, r#"<g id="legend" font-size="{}" fill="{TEXT}">"#, n(11.0 * px));
    for (i, entry) in legend_entries.iter().enumerate() {
        let x = x0 + (i % LEGEND_PER_ROW) as f64 * LEGEND_COL_PX * px;
        let y = legend_y + (i / LEGEND_PER_ROW) as f64 * LEGEND_ROW_PX * px;
        legend_swatch(&mut s, *entry, x, y, px);
        let _ = writeln!(s, r#"<text x="{}" y="{}">{}</text>"#, n(x + 20.0 * px), n(y + 9.0 * px), entry.label());
    }
    s.push_str("</g>\n");
    let _ = writeln!(
        s,
        r#"<text id="caption" x="{}" y="{}" font-size="{}" fill="{TEXT}">{}</text>"#,
        n(x0),
        n(legend_y + (legend_rows as f64 * LEGEND_ROW_PX + 14.0) * px),
        n(12.0 * px),
        esc(&caption(view))
    );
    s.push_str("</svg>\n");
    s
}

/// Writes [`plan_svg`] to `path` atomically: a temporary file `.<name>.tmp-<pid>-<n>` in the
/// same folder is written, flushed and synced, then renamed over `path`. On any error the
/// temporary file is removed and an existing file at `path` is left untouched; the error
/// names the path.
pub fn write_svg(view: &PlanView, path: &Path) -> std::io::Result<()> {
    write_atomic(path, plan_svg(view).as_bytes())
        .map_err(|e| std::io::Error::new(e.kind(), format!("cannot write the SVG file {}: {e}", path.display())))
}

/// The caption: the plan's numbers in one line.
fn caption(view: &PlanView) -> String {
    let p = view.plan;
    let st = &p.stats;
    let mut c = format!("{} · duration {:.3} s · planning {:.1} ms", p.system, p.duration, st.planning_ms);
    if st.planner == "trajopt" {
        // One QP per schedule: the tree's numbers mean nothing here; the generator sequence does.
        let seq: Vec<String> =
            p.segments.iter().map(|s| p.generators.get(s.generator).map_or("?".into(), |g| g.name.clone())).collect();
        let _ = write!(c, " · {} stretches ({}) · planner trajopt", p.segments.len(), seq.join(" → "));
        if let Some(cd) = &p.scene.coords {
            let _ = write!(c, " · axes {} across, {} up", cd[0], cd[1]);
        }
        return c;
    }
    if st.planner == "waypoints" {
        // Legs chained from the goal back: the generators in plan order, the legs evaluated.
        // Generators of one system often share its name: then the index tells them apart.
        let names: Vec<&String> = p.generators.iter().map(|g| &g.name).collect();
        let distinct = names.iter().enumerate().all(|(i, a)| names[..i].iter().all(|b| b != a));
        let mut seq: Vec<String> = Vec::new();
        let mut last = None;
        for s in &p.segments {
            if last != Some(s.generator) {
                // A plan read for a picture alone may lack generators: never index blindly.
                let name = names.get(s.generator).map_or("?", |n| n.as_str());
                seq.push(if distinct { name.to_string() } else { format!("{name}[{}]", s.generator) });
                last = Some(s.generator);
            }
        }
        let _ = write!(c, " · {} · {} legs tried · planner waypoints", seq.join(" → "), st.nodes);
        return c;
    }
    let _ =
        write!(c, " · {} nodes · {} collision checks · {} iterations", st.nodes, st.collision_checks, st.iterations);
    if !st.planner.is_empty() {
        let _ = write!(c, " · planner {}", st.planner);
    }
    let _ = write!(c, " · seed {}", st.seed);
    c
}

/// Kinds of legend entries, in the order they are listed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Legend {
    Obstacle,
    TimedObstacle,
    Goal,
    Funnel,
    Reference,
    Run,
    Tree,
    Waypoint,
    Start,
}

impl Legend {
    fn label(self) -> &'static str {
        match self {
            Legend::Obstacle => "obstacle",
            Legend::TimedObstacle => "obstacle, time window",
            Legend::Goal => "goal",
            Legend::Funnel => "funnel cross-section",
            Legend::Reference => "reference",
            Legend::Run => "closed-loop run",
            Legend::Tree => "planner tree",
            Legend::Waypoint => "waypoint",
            Legend::Start => "start",
        }
    }
}

/// The legend lists only what the picture shows.
fn legend_entries(view: &PlanView) -> Vec<Legend> {
    let obstacles = &view.plan.scene.obstacles;
    let mut v = Vec::new();
    if obstacles.iter().any(|o| o.time_window.is_none()) {
        v.push(Legend::Obstacle);
    }
    if obstacles.iter().any(|o| o.time_window.is_some()) {
        v.push(Legend::TimedObstacle);
    }
    v.push(Legend::Goal);
    if !view.sections.is_empty() {
        v.push(Legend::Funnel);
    }
    v.push(Legend::Reference);
    if !view.runs.is_empty() {
        v.push(Legend::Run);
    }
    if !view.tree.is_empty() {
        v.push(Legend::Tree);
    }
    if !waypoint_positions(view).is_empty() {
        v.push(Legend::Waypoint);
    }
    if start_position(view).is_some() {
        v.push(Legend::Start);
    }
    v
}

/// The scene's waypoints in the position plane (finite ones).
fn waypoint_positions(view: &PlanView) -> Vec<[f64; 2]> {
    if view.plan.scene.coords.is_some() {
        return Vec::new();
    }
    view.plan
        .scene
        .waypoints
        .iter()
        .filter(|w| w.len() >= 2 && w[0].is_finite() && w[1].is_finite())
        .map(|w| [w[0], w[1]])
        .collect()
}

/// A legend swatch 14 × 10 px with its top-left corner at `(x, y)` (SVG coordinates).
fn legend_swatch(s: &mut String, entry: Legend, x: f64, y: f64, px: f64) {
    let (sw, sh) = (14.0 * px, 10.0 * px);
    let rect = |s: &mut String, style: String| {
        let _ = writeln!(s, r#"<rect x="{}" y="{}" width="{}" height="{}" {style}/>"#, n(x), n(y), n(sw), n(sh));
    };
    let line = |s: &mut String, color: &str, width: f64, opacity: f64| {
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{color}" stroke-width="{}" stroke-opacity="{}"/>"#,
            n(x),
            n(y + 0.5 * sh),
            n(x + sw),
            n(y + 0.5 * sh),
            n(width * px),
            n(opacity)
        );
    };
    match entry {
        Legend::Obstacle => {
            rect(s, format!(r#"fill="{OBSTACLE_FILL}" stroke="{OBSTACLE_STROKE}" stroke-width="{}""#, n(px)))
        }
        Legend::TimedObstacle => rect(
            s,
            format!(
                r#"fill="{OBSTACLE_FILL}" fill-opacity="0.4" stroke="{OBSTACLE_STROKE}" stroke-width="{}" stroke-dasharray="{} {}""#,
                n(px),
                n(3.0 * px),
                n(2.0 * px)
            ),
        ),
        Legend::Goal => {
            rect(s, format!(r#"fill="{GOAL}" fill-opacity="0.1" stroke="{GOAL}" stroke-width="{}""#, n(1.5 * px)))
        }
        Legend::Funnel => {
            let _ = writeln!(
                s,
                r#"<ellipse cx="{}" cy="{}" rx="{}" ry="{}" fill="{FUNNEL_FILL}" fill-opacity="0.3" stroke="{FUNNEL_STROKE}" stroke-opacity="0.6" stroke-width="{}"/>"#,
                n(x + 0.5 * sw),
                n(y + 0.5 * sh),
                n(0.5 * sw),
                n(0.4 * sh),
                n(0.5 * px)
            );
        }
        Legend::Reference => line(s, REFERENCE, 2.0, 1.0),
        Legend::Run => line(s, RUN, 1.0, 0.9),
        Legend::Tree => line(s, TREE, 0.5, 0.6),
        Legend::Waypoint => {
            let _ = writeln!(
                s,
                r#"<circle cx="{}" cy="{}" r="{}" fill="white" stroke="{REFERENCE}" stroke-width="{}"/>"#,
                n(x + 0.5 * sw),
                n(y + 0.5 * sh),
                n(4.0 * px),
                n(1.5 * px)
            );
        }
        Legend::Start => {
            let _ = writeln!(
                s,
                r#"<circle cx="{}" cy="{}" r="{}" fill="{REFERENCE}"/>"#,
                n(x + 0.5 * sw),
                n(y + 0.5 * sh),
                n(4.0 * px)
            );
        }
    }
}

/// Appends `<polyline>`s through `points`, one per maximal run of finite points with at least
/// two points: a non-finite point breaks the line instead of dropping the whole of it.
fn polylines(s: &mut String, points: impl Iterator<Item = [f64; 2]>) {
    let mut run: Vec<[f64; 2]> = Vec::new();
    let flush = |s: &mut String, run: &mut Vec<[f64; 2]>| {
        if run.len() >= 2 {
            s.push_str(r#"<polyline points=""#);
            push_points(s, run);
            s.push_str("\"/>\n");
        }
        run.clear();
    };
    for p in points {
        if finite2(p) {
            run.push(p);
        } else {
            flush(s, &mut run);
        }
    }
    flush(s, &mut run);
}

/// `x,y x,y …` with y flipped.
fn push_points(s: &mut String, points: &[[f64; 2]]) {
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", n(p[0]), n(-p[1]));
    }
}

/// Appends a shape's element (`<rect>`, `<polygon>` or `<circle>`) with the style of the
/// enclosing group; a shape with a non-finite number or no area is left out.
fn shape(s: &mut String, shape: &Shape) {
    match shape {
        Shape::Box(_) => {
            if let Some([x0, y0, x1, y1]) = shape_bbox(shape) {
                let _ = writeln!(
                    s,
                    r#"<rect x="{}" y="{}" width="{}" height="{}"/>"#,
                    n(x0),
                    n(-y1),
                    n(x1 - x0),
                    n(y1 - y0)
                );
            }
        }
        Shape::Polygon(v) => {
            let pts: Vec<[f64; 2]> = v.iter().copied().filter(|&p| finite2(p)).collect();
            if pts.len() >= 3 && pts.len() == v.len() {
                s.push_str(r#"<polygon points=""#);
                push_points(s, &pts);
                s.push_str("\"/>\n");
            }
        }
        Shape::Disc { center, radius } => {
            if finite2(*center) && radius.is_finite() && *radius > 0.0 {
                let _ = writeln!(s, r#"<circle cx="{}" cy="{}" r="{}"/>"#, n(center[0]), n(-center[1]), n(*radius));
            }
        }
    }
}

/// The world bounding box `[xmin, ymin, xmax, ymax]` of a shape, `None` if it has a
/// non-finite number or is empty. A box given with its corners swapped is normalised.
fn shape_bbox(shape: &Shape) -> Option<[f64; 4]> {
    let bb = match shape {
        Shape::Box(b) => [b[0].min(b[2]), b[1].min(b[3]), b[0].max(b[2]), b[1].max(b[3])],
        Shape::Polygon(v) => {
            if v.is_empty() || !v.iter().all(|&p| finite2(p)) {
                return None;
            }
            v.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
                [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
            })
        }
        Shape::Disc { center, radius } => {
            [center[0] - radius, center[1] - radius, center[0] + radius, center[1] + radius]
        }
    };
    (bb.iter().all(|x| x.is_finite()) && bb[0] < bb[2] && bb[1] < bb[3]).then_some(bb)
}

/// The start position: the plan's start, else the scene's, else the first reference point.
fn start_position(view: &PlanView) -> Option<[f64; 2]> {
    let from = |v: &[f64]| (v.len() >= 2).then(|| [v[0], v[1]]).filter(|&p| finite2(p));
    view.start
        .filter(|&p| finite2(p))
        .or_else(|| from(&view.plan.start))
        .or_else(|| from(&view.plan.scene.start))
        .or_else(|| view.reference.iter().map(|&(_, p)| p).find(|&p| finite2(p)))
}

/// The frame: the workspace if it is a finite non-empty box, else the bounding box of what is
/// drawn (padded if it is a point), else `[-1, -1, 1, 1]`.
fn frame_bounds(view: &PlanView) -> [f64; 4] {
    let ws = view.plan.scene.workspace;
    let ok = |b: &[f64; 4]| {
        b.iter().all(|x| x.is_finite())
            && b[0] < b[2]
            && b[1] < b[3]
            && (b[2] - b[0]).is_finite()
            && (b[3] - b[1]).is_finite()
    };
    if ok(&ws) {
        return ws;
    }
    let mut bb = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut add = |b: [f64; 4]| {
        bb = [bb[0].min(b[0]), bb[1].min(b[1]), bb[2].max(b[2]), bb[3].max(b[3])];
    };
    let scene = &view.plan.scene;
    for s in scene.obstacles.iter().map(|o| &o.shape).chain(std::iter::once(&scene.goal)) {
        if let Some(b) = shape_bbox(s) {
            add(b);
        }
    }
    for (_, e) in &view.sections {
        let b = e.aabb();
        if b.iter().all(|x| x.is_finite()) {
            add(b);
        }
    }
    let pts = view
        .reference
        .iter()
        .map(|&(_, p)| p)
        .chain(view.tree.iter().flatten().copied())
        .chain(view.runs.iter().flatten().map(|&(_, p)| p))
        .chain(start_position(view));
    for p in pts.filter(|&p| finite2(p)) {
        add([p[0], p[1], p[0], p[1]]);
    }
    if !bb.iter().all(|x| x.is_finite()) {
        return [-1.0, -1.0, 1.0, 1.0];
    }
    // Pad a degenerate box so the scale stays finite and positive.
    let pad = |lo: f64, hi: f64| if hi - lo > 1e-9 { (lo, hi) } else { (lo - 1.0, hi + 1.0) };
    let (x0, x1) = pad(bb[0], bb[2]);
    let (y0, y1) = pad(bb[1], bb[3]);
    let b = [x0, y0, x1, y1];
    if ok(&b) {
        b
    } else {
        [-1.0, -1.0, 1.0, 1.0]
    }
}

/// A coordinate with at most four decimals and no trailing zeros. Non-finite numbers cannot
/// reach here through the drawing code; as a last guard they print as 0, and magnitudes are
/// clamped to 1e12 so a wild number cannot produce a huge literal.
fn n(x: f64) -> String {
    let x = if x.is_finite() { x.clamp(-1e12, 1e12) } else { 0.0 };
    let mut t = format!("{x:.4}");
    if t.contains('.') {
        while t.ends_with('0') {
            t.pop();
        }
        if t.ends_with('.') {
            t.pop();
        }
    }
    if t == "-0" {
        t = "0".into();
    }
    t
}

/// A time for a label: like [`n`] but printing non-finite values as they are (`inf`, `NaN`).
fn short(x: f64) -> String {
    if x.is_finite() {
        n(x)
    } else {
        format!("{x}")
    }
}

/// Escapes text for XML content and attribute values.
fn esc(t: &str) -> String {
    let mut o = String::with_capacity(t.len());
    for c in t.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0 text.
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => o.push('?'),
            c => o.push(c),
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::test_support::{entries, plan, scratch_dir, view};

    /// Checks that tags are balanced and properly nested (no XML crate: a tag scanner is
    /// enough for what `plan_svg` writes) and returns the element names in document order.
    fn well_formed(svg: &str) -> Vec<String> {
        let mut stack: Vec<String> = Vec::new();
        let mut names = Vec::new();
        let mut rest = svg;
        let mut roots = 0;
        while let Some(i) = rest.find('<') {
            let text = &rest[..i];
            assert!(!text.contains('>'), "stray `>` in text {text:?}");
            for (k, _) in text.match_indices('&') {
                let ent = &text[k..];
                assert!(
                    ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"].iter().any(|e| ent.starts_with(e)),
                    "bare `&` in {text:?}"
                );
            }
            let j = rest[i..].find('>').expect("an unclosed `<`") + i;
            let tag = &rest[i + 1..j];
            rest = &rest[j + 1..];
            if tag.starts_with('?') {
                assert!(tag.ends_with('?'));
                continue;
            }
            assert_eq!(tag.matches('"').count() % 2, 0, "unbalanced quotes in <{tag}>");
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(name.trim()), "mismatched </{name}>");
                continue;
            }
            let name = tag.split_whitespace().next().unwrap_or("").trim_end_matches('/').to_string();
            assert!(!name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric()), "bad tag <{tag}>");
            if stack.is_empty() {
                roots += 1;
            }
            names.push(name.clone());
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert_eq!(roots, 1, "one root element");
        names
    }

    /// The part of `svg` inside `<g id="{id}" …>…</g>` (groups are not nested).
    fn group<'a>(svg: &'a str, id: &str) -> &'a str {
        let start = svg.find(&format!(r#"<g id="{id}""#)).unwrap_or_else(|| panic!("no group {id}"));
        let end = svg[start..].find("</g>").expect("a closed group") + start;
        &svg[start..end]
    }

    #[test]
    fn svg_draws_every_part_and_is_well_formed() {
        let p = plan();
        let v = view(&p);
        let svg = plan_svg(&v);
        let names = well_formed(&svg);
        assert_eq!(names[0], "svg");
        assert!(svg.contains(r#"viewBox=""#) && svg.contains(r#"width="800""#));

        let funnel = group(&svg, "funnel");
        assert_eq!(funnel.matches("<ellipse").count(), v.sections.len());
        // The disc needs no rotation, the rotated sections do.
        assert_eq!(funnel.matches("rotate(").count(), v.sections.len() - 1);

        let obstacles = group(&svg, "obstacles");
        assert_eq!(obstacles.matches("<rect").count(), 1);
        assert_eq!(obstacles.matches("<polygon").count(), 1);
        let timed = group(&svg, "timed-obstacles");
        assert!(timed.contains("stroke-dasharray") && timed.matches("<circle").count() == 1);
        assert!(group(&svg, "labels").contains("t ∈ [1, 3] s"));
        assert_eq!(group(&svg, "goal").matches("<rect").count(), 1);
        assert_eq!(group(&svg, "tree").matches("<polyline").count(), 2);
        assert_eq!(group(&svg, "runs").matches("<polyline").count(), 1);
        assert_eq!(group(&svg, "reference").matches("<polyline").count(), 1);
        assert!(svg.contains(r#"<circle id="start" cx="-3" cy="6""#), "start dot with y flipped");
        // The workspace frame with y flipped: [-5, -8, 5, 8] is x = -5, y = -8 in SVG.
        assert!(svg.contains(r#"<rect id="workspace" x="-5" y="-8" width="10" height="16""#));
        let caption = &svg[svg.find(r#"id="caption""#).expect("a caption")..];
        for want in ["bicycle", "duration 2.000 s", "planning 12.5 ms", "42 nodes", "1234 collision checks"] {
            assert!(caption.contains(want), "caption lacks {want}");
        }
        for label in [
            "obstacle",
            "obstacle, time window",
            "goal",
            "funnel cross-section",
            "reference",
            "closed-loop run",
            "planner tree",
            "start",
        ] {
            assert!(group(&svg, "legend").contains(&format!(">{label}<")), "legend lacks {label}");
        }
        assert_eq!(svg, plan_svg(&v), "deterministic");
    }

    #[test]
    fn waypoints_are_drawn_and_named_in_the_legend_and_caption() {
        let mut p = plan();
        p.scene.waypoints = vec![vec![1.0, 2.0], vec![-2.0, 3.0, 0.5, 1.0]];
        p.stats.planner = "waypoints".into();
        let svg = plan_svg(&view(&p));
        well_formed(&svg);
        let w = group(&svg, "waypoints");
        assert_eq!(w.matches("<circle").count(), 2);
        assert!(w.contains(r#"cx="1" cy="-2""#), "y flipped: {w}");
        assert!(group(&svg, "legend").contains(">waypoint<"));
        let caption = &svg[svg.find(r#"id="caption""#).unwrap()..];
        assert!(caption.contains("legs tried") && caption.contains("planner waypoints"), "{caption}");
        // Without waypoints: no group, no legend entry.
        let svg = plan_svg(&view(&plan()));
        assert!(!svg.contains(r#"id="waypoints""#) && !svg.contains(">waypoint<"));
    }

    #[test]
    fn ellipses_are_rotated_to_the_major_axis() {
        let p = plan();
        let mut v = view(&p);
        // Major axis along the world diagonal y = x: world 45°, SVG −45° (y flipped).
        let e = crate::collision::Ellipse::new([1.0, 2.0], [[2.5, 1.5], [1.5, 2.5]]).unwrap();
        v.sections = vec![(0.0, e)];
        let svg = plan_svg(&v);
        let funnel = group(&svg, "funnel");
        assert!(funnel.contains(r#"<ellipse cx="1" cy="-2" rx="2" ry="1" transform="rotate(-45 1 -2)"/>"#), "{funnel}");
        // Major axis along world y: rotated by ±90°.
        let e = crate::collision::Ellipse::new([0.0, 0.0], [[1.0, 0.0], [0.0, 4.0]]).unwrap();
        v.sections = vec![(0.0, e)];
        let svg = plan_svg(&v);
        assert!(group(&svg, "funnel").contains(r#"rx="2" ry="1" transform="rotate(-90 0 0)""#));
    }

    #[test]
    fn non_finite_numbers_never_panic_and_are_left_out() {
        let mut p = plan();
        p.scene.workspace = [f64::NAN, 0.0, 1.0, 1.0];
        p.scene.obstacles[0].shape = Shape::Box([0.0, f64::INFINITY, 1.0, 2.0]);
        p.scene.obstacles[2].time_window = Some([f64::NAN, f64::INFINITY]);
        p.system = "a <b> & \"c\"".into();
        p.duration = f64::NAN;
        p.start = vec![f64::NAN];
        let mut v = view(&p);
        v.reference.insert(2, (f64::NAN, [f64::NAN, 0.0]));
        v.tree.push(vec![[f64::INFINITY, 0.0]]);
        v.runs.push(vec![]);
        let svg = plan_svg(&v);
        well_formed(&svg);
        assert!(!svg.contains("NaN\"") && !svg.contains("inf\""), "no non-finite attribute");
        assert_eq!(group(&svg, "obstacles").matches("<rect").count(), 0, "the broken box is left out");
        assert_eq!(group(&svg, "reference").matches("<polyline").count(), 2, "the NaN splits the line");
        assert!(svg.contains("a &lt;b&gt; &amp; &quot;c&quot;"));

        // An empty view of a plan with nothing finite still gives a picture.
        let mut p = plan();
        p.scene.workspace = [f64::NAN; 4];
        p.scene.obstacles.clear();
        p.scene.goal = Shape::Disc { center: [f64::NAN, 0.0], radius: 1.0 };
        p.start.clear();
        p.scene.start.clear();
        let v = PlanView { plan: &p, sections: vec![], reference: vec![], tree: vec![], runs: vec![], start: None };
        well_formed(&plan_svg(&v));
    }

    #[test]
    fn numbers_have_at_most_four_decimals() {
        assert_eq!(n(1.0), "1");
        assert_eq!(n(-0.00001), "0");
        assert_eq!(n(1.23456789), "1.2346");
        assert_eq!(n(-2.5), "-2.5");
        assert_eq!(n(f64::NAN), "0");
        assert_eq!(n(1e300), "1000000000000");
    }

    #[test]
    fn write_svg_replaces_the_target_atomically() {
        let dir = scratch_dir("svg-ok");
        let target = dir.join("plan.svg");
        std::fs::write(&target, "old").unwrap();
        let p = plan();
        let v = view(&p);
        write_svg(&v, &target).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), plan_svg(&v));
        assert_eq!(entries(&dir), ["plan.svg"], "no temporary file is left");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_write_leaves_a_directory_target_untouched() {
        let dir = scratch_dir("svg-dir");
        let target = dir.join("plan.svg");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("inside"), "keep").unwrap();
        let p = plan();
        let err = write_svg(&view(&p), &target).unwrap_err();
        assert!(err.to_string().contains("plan.svg"), "the error names the path: {err}");
        assert_eq!(std::fs::read_to_string(target.join("inside")).unwrap(), "keep");
        assert_eq!(entries(&dir), ["plan.svg"], "the temporary file is removed");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_failed_write_leaves_the_target_in_a_read_only_folder_untouched() {
        let dir = scratch_dir("svg-ro");
        let target = dir.join("plan.svg");
        std::fs::write(&target, "old").unwrap();
        let p = plan();
        let v = view(&p);
        let outcome = crate::export::test_support::with_read_only_dir(&dir, || write_svg(&v, &target));
        match outcome {
            Some(r) => assert!(r.is_err(), "writing into a read-only folder must fail"),
            None => eprintln!("the folder stays writable (running as root?): nothing to check"),
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(entries(&dir), ["plan.svg"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Writes the test view to `$FUNNELGEN_SVG_SAMPLE` (default: `funnelgen-sample.svg` in the
    /// temporary folder) to look at. Ignored by default so that a test run leaves no files
    /// behind: `cargo test -p funnel-rrt -- --ignored write_sample_svg`.
    #[test]
    #[ignore = "writes a sample picture to look at"]
    fn write_sample_svg() {
        let path = std::env::var_os("FUNNELGEN_SVG_SAMPLE")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| std::env::temp_dir().join("funnelgen-sample.svg"));
        let p = plan();
        write_svg(&view(&p), &path).unwrap();
        eprintln!("wrote {}", path.display());
    }
}
