//! Pictures of plans in space: `SpatialView::of_plan` of a real quadrotor plan through its 3D
//! forest (one reference point and one cross-section per sample, each centred at its reference
//! position), its MCAP read back (the tube, the vehicle at increasing times), an airplane's
//! vehicle turned to its heading, and plans with non-finite or missing numbers drawn without a
//! panic.
//!
//! Run: `cargo test --profile ci -p funnel-rrt --test export3d`
//! The plan fixture of `tests/python/test_mcap.py` is written by the ignored
//! `write_the_plan_fixture` (see tests/fixtures/README.md).

use foxglove::messages::SceneUpdate;
use foxglove::Decode;
use funnel_core::FunnelGenerator;
use funnel_rrt::export::mcap::{TOPIC_FUNNEL, TOPIC_OBSTACLES, TOPIC_REFERENCE, TOPIC_VEHICLE};
use funnel_rrt::export::{spatial_svg, write_spatial_mcap, SpatialView};
use funnel_rrt::plan::{AnyPlan, SpatialPlan};
use funnel_rrt::scene::AnyScene;
use funnel_rrt::{plan, PlannerOptions, Problem, ProblemOptions};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The plan of `robot` through its forest with `seed`.
fn forest_plan(robot: &str, seed: u64) -> SpatialPlan {
    let text = std::fs::read_to_string(root().join(format!("examples/scenes/robots/{robot}_forest3d.json"))).unwrap();
    let AnyScene::Spatial(scene) = AnyScene::from_json(&text).unwrap() else { panic!("a 3D scene") };
    let g = FunnelGenerator::load(&root().join(format!("tests/fixtures/robots/{robot}.json"))).unwrap();
    let problem = Problem::new(scene, vec![g], ProblemOptions::default()).unwrap();
    let outcome = plan(&problem, &PlannerOptions { seed, ..Default::default() }).unwrap();
    outcome.plan.unwrap_or_else(|| panic!("{robot}: seed {seed} finds a plan"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("funnelgen-export3d-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every scene update of `topic`, with its log time.
fn updates(bytes: &[u8], topic: &str) -> Vec<(u64, SceneUpdate)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, SceneUpdate::decode(&m.data[..]).unwrap()))
        .collect()
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn a_quadrotor_plan_is_drawn_at_every_sample_and_logged_with_its_vehicle() {
    let p = forest_plan("quadrotor", 1);
    let view = SpatialView::of_plan(&p).unwrap();
    let samples: Vec<(f64, usize, usize)> = p.samples().collect();
    assert_eq!(view.reference.len(), samples.len());
    assert_eq!(view.sections.len(), samples.len(), "a cross-section at every sample");
    assert!(view.yaw.is_empty(), "the quadrotor has no heading");
    for (((t, k, j), (tr, r)), (ts, e)) in samples.iter().zip(&view.reference).zip(&view.sections) {
        assert_eq!((t, t), (tr, ts));
        let x = &p.segments[*k].states[*j];
        assert_eq!(*r, [x[0], x[1], x[2]], "the position states (px, py, pz)");
        // The tracking box is ±0.3 m per axis, so the funnel's centre is within it.
        assert!(distance(e.center(), *r) < 0.3, "at t = {t}: centre {:?} vs {r:?}", e.center());
        assert!(e.semi_axes()[0] <= 0.3 * 3f64.sqrt() + 1e-9, "at t = {t}: {:?}", e.semi_axes());
    }

    let dir = scratch("quadrotor");
    let path = dir.join("plan.mcap");
    write_spatial_mcap(&view, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    eprintln!("{} samples, MCAP {} bytes", samples.len(), bytes.len());

    // The vehicle: one update per sample at its time, increasing, always the same entity.
    let vehicle = updates(&bytes, TOPIC_VEHICLE);
    assert_eq!(vehicle.len(), samples.len());
    assert!(vehicle.windows(2).all(|w| w[0].0 < w[1].0), "the vehicle's times increase");
    for ((ns, u), (t, r)) in vehicle.iter().zip(&view.reference) {
        assert_eq!(*ns, (t * 1e9).round() as u64);
        let e = &u.entities[0];
        assert_eq!(e.id, "vehicle");
        let c = e.cubes[0].pose.as_ref().unwrap();
        let (pos, q) = (c.position.as_ref().unwrap(), c.orientation.as_ref().unwrap());
        assert_eq!([pos.x, pos.y, pos.z], *r);
        assert_eq!((q.x, q.y, q.z, q.w), (0.0, 0.0, 0.0, 1.0), "axis-aligned without a heading");
    }
    // The funnel: the tube at 0, spaced along the path, then the current one per sample.
    let funnel = updates(&bytes, TOPIC_FUNNEL);
    assert_eq!(funnel.len(), 1 + view.sections.len());
    let tube = &funnel[0].1.entities[0];
    assert_eq!((funnel[0].0, tube.id.as_str()), (0, "funnel/tube"));
    eprintln!("tube: {} of {} cross-sections", tube.spheres.len(), view.sections.len());
    assert!(tube.spheres.len() >= 2 && tube.spheres.len() < view.sections.len() / 4);
    let centre = |s: &foxglove::messages::SpherePrimitive| {
        let p = s.pose.as_ref().unwrap().position.as_ref().unwrap();
        [p.x, p.y, p.z]
    };
    let ends = [view.sections[0].1.center(), view.sections[view.sections.len() - 1].1.center()];
    assert_eq!([centre(&tube.spheres[0]), centre(&tube.spheres[tube.spheres.len() - 1])], ends);
    for w in tube.spheres.windows(2) {
        // Kept spheres are at least a smallest semi-axis apart and never far apart (gaps stay
        // below a semi-axis plus a sample's step; 0.3 m bounds both for this plan).
        let gap = distance(centre(&w[0]), centre(&w[1]));
        assert!(gap < 0.6, "a gap of {gap} m in the tube");
    }
    assert!(funnel[1..].iter().all(|(_, u)| u.entities[0].id == "funnel"));
    assert_eq!(updates(&bytes, TOPIC_REFERENCE)[0].1.entities[0].lines[0].points.len(), samples.len());
    assert!(updates(&bytes, TOPIC_OBSTACLES)[0].1.entities.len() > p.scene.obstacles.len());

    // The SVG: both views, the tube's sections in each (as many as the MCAP's tube), the path
    // in each.
    let svg = spatial_svg(&view);
    assert_eq!(svg.matches("<ellipse").count(), 2 * tube.spheres.len());
    assert_eq!(svg.matches("<polyline").count(), 2);
    assert!(!svg.contains("NaN"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_airplanes_vehicle_is_turned_to_its_heading() {
    let p = forest_plan("airplane", 1);
    let view = SpatialView::of_plan(&p).unwrap();
    let system = p.system().unwrap();
    let h = system.frame().and_then(|f| f.heading).expect("the airplane has a heading");
    assert_eq!(view.yaw.len(), view.reference.len());
    let bytes = {
        let dir = scratch("airplane");
        write_spatial_mcap(&view, &dir.join("a.mcap")).unwrap();
        let b = std::fs::read(dir.join("a.mcap")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        b
    };
    let vehicle = updates(&bytes, TOPIC_VEHICLE);
    assert_eq!(vehicle.len(), view.reference.len());
    for (((t, k, j), yaw), (_, u)) in p.samples().zip(&view.yaw).zip(&vehicle) {
        let psi = p.segments[k].states[j][h.state];
        let (tv, _) = h.convention.axes(psi);
        // The cube's long side (its x axis) turned by the pose is the direction of travel.
        let q = u.entities[0].cubes[0].pose.as_ref().unwrap().orientation.unwrap();
        let along = [1.0 - 2.0 * (q.y * q.y + q.z * q.z), 2.0 * (q.x * q.y + q.w * q.z)];
        assert!((along[0] - tv[0]).abs() < 1e-9 && (along[1] - tv[1]).abs() < 1e-9, "at t = {t}: {along:?} vs {tv:?}");
        assert!((yaw - tv[1].atan2(tv[0])).abs() < 1e-12);
    }
}

#[test]
fn non_finite_and_missing_plan_numbers_never_panic() {
    let good = forest_plan("quadrotor", 10);
    let n = good.samples().count();
    let mut cases: Vec<(&str, SpatialPlan)> = Vec::new();
    for (i, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY].into_iter().enumerate() {
        let mut p = good.clone();
        p.segments[0].states[1][i] = bad;
        p.segments[0].states[2][3 + i] = bad;
        cases.push(("a non-finite state", p));
        let mut p = good.clone();
        p.segments[0].dt = bad;
        cases.push(("a non-finite step", p));
        let mut p = good.clone();
        p.segments[0].clock0 = bad;
        p.segments[0].t0 = bad;
        cases.push(("a non-finite clock", p));
        let mut p = good.clone();
        p.scene.workspace[i] = bad;
        cases.push(("a non-finite workspace", p));
    }
    let mut p = good.clone();
    p.segments[0].states[0].truncate(2);
    p.segments[0].states[1].clear();
    cases.push(("states too short", p));
    let mut p = good.clone();
    p.segments[0].states.clear();
    cases.push(("a segment without states", p));
    let mut p = good.clone();
    p.segments.clear();
    cases.push(("no segment", p));
    let mut p = good.clone();
    p.segments[0].generator = 7;
    cases.push(("a generator that is not there", p));
    let mut p = good.clone();
    p.generators.clear();
    cases.push(("no generator", p));
    let dir = scratch("non-finite");
    for (what, p) in &cases {
        match SpatialView::of_plan(p) {
            Ok(view) => {
                assert!(view.reference.len() <= n && view.sections.len() <= n, "{what}");
                assert!(!spatial_svg(&view).contains("NaN"), "{what}");
                write_spatial_mcap(&view, &dir.join("p.mcap")).unwrap_or_else(|e| panic!("{what}: {e}"));
            }
            Err(e) => {
                let msg = e.to_string();
                eprintln!("{what}: {msg}");
                assert!(!msg.is_empty(), "{what}");
            }
        }
    }
    // Each missing part is named.
    let err = |k: usize| SpatialView::of_plan(&cases[cases.len() - 4 + k].1).unwrap_err().to_string();
    assert!(err(0).contains("segment 0 has no state"), "{}", err(0));
    assert!(err(1).contains("no segment"), "{}", err(1));
    assert!(err(2).contains("generator 7"), "{}", err(2));
    assert!(err(3).contains("no generator"), "{}", err(3));
    // Short states keep their samples but give no cross-section there.
    let short = SpatialView::of_plan(&cases[cases.len() - 5].1).unwrap();
    assert_eq!((short.reference.len(), short.sections.len()), (n, n - 2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed plan fixture reads as a plan in space and draws.
#[test]
fn the_plan_fixture_reads_as_a_plan_in_space() {
    let plan = AnyPlan::load(&root().join("tests/fixtures/robots/quadrotor_forest3d_plan.json")).unwrap();
    let p = plan.spatial().expect("a plan in space");
    let view = SpatialView::of_plan(p).unwrap();
    assert_eq!(view.sections.len(), p.samples().count());
}

/// Writes the plan fixture of `tests/python/test_mcap.py`:
/// `cargo test --profile ci -p funnel-rrt --test export3d -- --ignored write_the_plan_fixture`.
#[test]
#[ignore = "writes tests/fixtures/robots/quadrotor_forest3d_plan.json"]
fn write_the_plan_fixture() {
    let p = forest_plan("quadrotor", 10);
    let path = root().join("tests/fixtures/robots/quadrotor_forest3d_plan.json");
    // Compact JSON (the plan reader takes any layout): half the size of `Plan::save`'s.
    std::fs::write(&path, serde_json::to_string(&p).unwrap()).unwrap();
    eprintln!("wrote {} ({} samples)", path.display(), p.samples().count());
}
