//! Pictures and logs of a plan: SVG for a quick look, MCAP with Foxglove's schemas for
//! Foxglove Studio and for scripts.
//!
//! Both exporters draw the same [`PlanView`]: the plan, the funnel cross-sections along its
//! reference, optionally the planner's tree and closed-loop runs of the true system. In space,
//! [`spatial`] draws a [`SpatialView`] — a 3D scene and, when there is one, a reference with
//! its ellipsoidal cross-sections — as MCAP (Foxglove's `SceneUpdate` primitives) and as an
//! SVG of a top and a side view.
//!
//! Neither exporter panics on any view: a non-finite number (a NaN position, an infinite time)
//! drops the element it belongs to — a point of a polyline, a cross-section, an obstacle — and
//! never the whole picture. Both write their file atomically (a temporary file in the target's
//! folder, synced, then renamed over the target), so a reader never sees half a file and a
//! failed write leaves an existing file as it was.

pub mod mcap;
pub mod spatial;
pub mod svg;

pub use self::mcap::{write_mcap, ExportError};
pub use self::spatial::{spatial_svg, write_spatial_mcap, write_spatial_svg, SpatialView};
pub use self::svg::{plan_svg, write_svg};

use crate::collision::Ellipse;
use crate::plan::Plan;

/// What a picture of a plan shows. Positions are world `(x, y)`.
#[derive(Clone, Debug)]
pub struct PlanView<'a> {
    /// The plan (its scene, reference and generators).
    pub plan: &'a Plan,
    /// The funnel's position cross-section at reference samples, `(plan time, ellipse)`, in time order.
    pub sections: Vec<(f64, Ellipse)>,
    /// The reference position at every sample, `(plan time, [x, y])`, in time order.
    pub reference: Vec<(f64, [f64; 2])>,
    /// Edges of the planner's tree as polylines (drawn faint); may be empty.
    pub tree: Vec<Vec<[f64; 2]>>,
    /// Closed-loop runs of the true system, each `(plan time, [x, y])` in time order; may be empty.
    pub runs: Vec<Vec<(f64, [f64; 2])>>,
    /// The true start's position, when known (else the pictures take the start's first two
    /// entries, or the first reference point).
    pub start: Option<[f64; 2]>,
}

impl<'a> PlanView<'a> {
    /// The picture of a plan as it stands: its funnel cross-sections along the reference
    /// ([`crate::check::plan_sections`]) and the reference positions; no tree and no runs.
    ///
    /// A scene in state coordinates (`coords = ["t", x_i]`) is drawn in its own plane: time
    /// across, `x_i` up, the funnel's interval of `x_i` at each sample.
    pub fn of(plan: &'a Plan) -> Result<Self, crate::plan::PlanError> {
        if let Some((sections, reference)) = crate::check::coords_picture(plan)? {
            return Ok(PlanView { plan, sections, reference, tree: Vec::new(), runs: Vec::new(), start: None });
        }
        let sections = crate::check::plan_sections(plan)?;
        let [i, j] = plan.position_states()?;
        let reference = plan
            .samples()
            .map(|(t, k, s)| (t, [plan.segments[k].states[s][i], plan.segments[k].states[s][j]]))
            .collect();
        let start = (plan.start.len() > i.max(j)).then(|| [plan.start[i], plan.start[j]]);
        Ok(PlanView { plan, sections, reference, tree: Vec::new(), runs: Vec::new(), start })
    }
}

/// The angle of the ellipse's major axis from the world x axis, radians in `(−π/2, π/2]`.
///
/// For `Σ = [[p, q], [q, r]]` the eigenvector of the larger eigenvalue makes the angle
/// `½·atan2(2q, p − r)`; a disc (`q = 0`, `p = r`) gets 0.
pub(crate) fn major_axis_angle(e: &Ellipse) -> f64 {
    let [[p, q], [_, r]] = e.shape();
    let theta = 0.5 * (2.0 * q).atan2(p - r);
    if theta.is_finite() {
        theta
    } else {
        0.0
    }
}

/// The semi-axes `(a, b)` and the major-axis angle of a cross-section, or `None` when a
/// semi-axis is not a finite positive number (a shape so large it overflows, or degenerate).
pub(crate) fn section_geometry(e: &Ellipse) -> Option<(f64, f64, f64)> {
    let (a, b) = e.semi_axes();
    (a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0).then(|| (a, b, major_axis_angle(e)))
}

/// True if both coordinates are finite.
pub(crate) fn finite2(p: [f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// Every export is written atomically by the one writer of the project.
pub(crate) use funnel_core::atomic::write_atomic_io as write_atomic;

#[cfg(test)]
pub(crate) mod test_support {
    //! A small hand-made plan and view shared by the exporters' tests.

    use super::PlanView;
    use crate::collision::Ellipse;
    use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
    use crate::scene::{Obstacle, Scene, Shape};
    use std::path::{Path, PathBuf};

    /// A plan with a box, a polygon, a time-windowed disc and a goal box; one segment of five
    /// states. No generators: the exporters never read them beyond their names.
    pub(crate) fn plan() -> Plan {
        let scene = Scene {
            workspace: [-5.0, -8.0, 5.0, 8.0],
            obstacles: vec![
                Obstacle { shape: Shape::Box([-1.0, -1.0, 1.0, 1.0]), time_window: None },
                Obstacle { shape: Shape::Polygon(vec![[2.0, 0.0], [3.0, 0.0], [2.5, 1.0]]), time_window: None },
                Obstacle { shape: Shape::Disc { center: [0.0, 4.0], radius: 0.5 }, time_window: Some([1.0, 3.0]) },
            ],
            start: vec![-3.0, -6.0, 0.0, 1.0],
            goal: Shape::Box([-0.5, 5.5, 0.5, 6.5]),
            coords: None,
            waypoints: vec![],
        };
        let states: Vec<Vec<f64>> =
            (0..5).map(|k| vec![-3.0 + 0.5 * k as f64, -6.0 + 0.25 * k as f64, 0.4, 1.0]).collect();
        Plan {
            format: PLAN_FORMAT.into(),
            system: "bicycle".into(),
            scene,
            generators: vec![],
            start: vec![-3.0, -6.0, 0.0, 1.0],
            segments: vec![Segment {
                generator: 0,
                t0: 0.0,
                clock0: 0.0,
                dt: 0.5,
                states,
                inputs: vec![vec![0.0, 0.0]; 4],
            }],
            duration: 2.0,
            stats: PlanStats {
                seed: 7,
                planning_ms: 12.5,
                nodes: 42,
                collision_checks: 1234,
                iterations: 99,
                duration_before_shortcut: 3.0,
                planner: "rrt".into(),
            },
        }
    }

    /// A view of [`plan`]: four cross-sections (one a disc, the others rotated), the reference
    /// at every state, a two-edge tree and one run.
    pub(crate) fn view(plan: &Plan) -> PlanView<'_> {
        let seg = &plan.segments[0];
        let reference: Vec<(f64, [f64; 2])> =
            seg.states.iter().enumerate().map(|(k, x)| (seg.t0 + seg.dt * k as f64, [x[0], x[1]])).collect();
        let sections = reference
            .iter()
            .take(4)
            .enumerate()
            .map(|(k, &(t, c))| {
                let e = if k == 0 {
                    Ellipse::disc(c, 0.3)
                } else {
                    Ellipse::new(c, [[0.09, 0.015 * k as f64], [0.015 * k as f64, 0.04]])
                };
                (t, e.expect("a valid ellipse"))
            })
            .collect();
        PlanView {
            plan,
            sections,
            reference: reference.clone(),
            tree: vec![vec![[-3.0, -6.0], [-2.0, -5.0]], vec![[-2.0, -5.0], [-1.0, -5.5]]],
            runs: vec![reference.iter().map(|&(t, p)| (t, [p[0] + 0.05, p[1] - 0.02])).collect()],
            start: None,
        }
    }

    /// A fresh empty folder under the system's temporary folder, unique per test and process.
    pub(crate) fn scratch_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("funnelgen-export-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("create a scratch folder");
        d
    }

    /// Names of the entries of a folder, sorted.
    pub(crate) fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("read the folder")
            .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Makes `dir` read-only, runs `f`, restores the permissions. Returns `None` (and does not
    /// run `f`) when the folder stays writable anyway, e.g. for root, so such a test has
    /// nothing to check.
    #[cfg(unix)]
    pub(crate) fn with_read_only_dir<R>(dir: &Path, f: impl FnOnce() -> R) -> Option<R> {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).expect("chmod");
        let probe = dir.join(".probe");
        let writable = std::fs::File::create(&probe).is_ok();
        let r = if writable {
            let _ = std::fs::remove_file(&probe);
            None
        } else {
            Some(f())
        };
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).expect("chmod back");
        r
    }
}
