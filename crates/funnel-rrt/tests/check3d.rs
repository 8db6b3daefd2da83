//! The independent re-check of plans in space (`check_spatial_plan`): the quadrotor's and the
//! airplane's plans through their 3D forests pass it with 200 closed-loop runs of the true
//! system, and tampered plans are caught — a reference through an obstacle, a goal the final
//! funnel misses, a reference outside its generator's region (an input past its bound, a region
//! narrowed and sealed again), a region edited without a seal.
//!
//! Run: `cargo test --profile ci -p funnel-rrt --test check3d`

use funnel_core::FunnelGenerator;
use funnel_rrt::scene::{AnyScene, Obstacle3, Shape3, SpatialScene};
use funnel_rrt::{
    check_any_plan, check_spatial_plan, plan, AnyPlan, CheckOptions, PlanError, PlannerOptions, Problem,
    ProblemOptions, SpatialPlan,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn forest(robot: &str) -> SpatialScene {
    let path = root(&format!("examples/scenes/robots/{robot}_forest3d.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    match AnyScene::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
        AnyScene::Spatial(s) => s,
        AnyScene::Planar(_) => panic!("{}: a planar scene", path.display()),
    }
}

fn generator(robot: &str) -> FunnelGenerator {
    FunnelGenerator::load(&root(&format!("tests/fixtures/robots/{robot}.json"))).unwrap()
}

/// The robot's plan through its forest with `seed`.
fn solve(robot: &str, seed: u64) -> SpatialPlan {
    let problem = Problem::new(forest(robot), vec![generator(robot)], ProblemOptions::default()).unwrap();
    let o = plan(&problem, &PlannerOptions { seed, ..PlannerOptions::default() }).unwrap();
    o.plan.unwrap_or_else(|| panic!("{robot}, seed {seed}: no plan: {:?}", o.failure))
}

fn no_runs() -> CheckOptions {
    CheckOptions { trials: 0, ..CheckOptions::default() }
}

#[test]
fn the_flying_robots_plans_pass_the_check_with_200_runs() {
    for (robot, seed) in [("quadrotor", 1), ("airplane", 1)] {
        let p = solve(robot, seed);
        let t = Instant::now();
        // RK4 at 10 ms (the command line's default is 2 ms): both closed loops are smooth and
        // far slower than 100 rad/s, and 200 runs of a 30 s plan stay a few seconds.
        let r =
            check_spatial_plan(&p, &CheckOptions { trials: 200, seed, dt: 1e-2, ..CheckOptions::default() }).unwrap();
        eprintln!(
            "{robot}: a plan of {:.1} s checked with 200 runs in {:.2} s (max V/beta {:.3})",
            p.duration,
            t.elapsed().as_secs_f64(),
            r.max_level
        );
        assert!(r.passed(), "{robot}: {r:?}");
        assert!(r.problems.is_empty(), "{robot}: {:?}", r.problems);
        assert_eq!((r.trials, r.funnel_escapes, r.collisions, r.goal_misses), (200, 0, 0, 0), "{robot}");
        assert!(r.reference_error < 1e-8, "{robot}: {}", r.reference_error);
        assert!(r.scene_samples > 0 && r.max_level > 0.0 && r.max_level <= 1.0 + 1e-6, "{robot}: {r:?}");
        // Read back from its file, the plan is checked the same by the reader of either dimension.
        let any = AnyPlan::from_json(&p.to_json()).unwrap();
        assert_eq!(any.dimension(), 3);
        let again = check_any_plan(&any, &no_runs()).unwrap();
        assert!(again.passed(), "{robot}: {again:?}");
        assert_eq!(again.scene_samples, r.scene_samples);
    }
}

/// A reference sample's position, near the middle of the plan.
fn middle_position(p: &SpatialPlan) -> [f64; 3] {
    let s = &p.segments[p.segments.len() / 2];
    let x = &s.states[s.states.len() / 2];
    [x[0], x[1], x[2]]
}

#[test]
fn a_reference_through_an_obstacle_is_named() {
    let p = solve("quadrotor", 10);
    // A sphere on the reference, far from the start and the goal.
    let mut blocked = p.clone();
    let centre = middle_position(&p);
    blocked
        .scene
        .obstacles
        .push(Obstacle3 { shape: Shape3::Sphere { center: centre, radius: 0.3 }, time_window: None });
    let index = blocked.scene.obstacles.len() - 1;
    let r = check_spatial_plan(&blocked, &CheckOptions { trials: 10, ..CheckOptions::default() }).unwrap();
    assert!(!r.passed());
    let named = format!("meets obstacle {index}");
    assert!(r.problems.iter().any(|m| m.contains(&named)), "{:?}", r.problems);
    // The true system follows the reference into it.
    assert!(r.collisions > 0, "{r:?}");
    // Present only after the plan ends, it is no obstacle to it.
    let mut late = blocked.clone();
    late.scene.obstacles[index].time_window = Some([p.duration + 10.0, p.duration + 20.0]);
    assert!(check_spatial_plan(&late, &no_runs()).unwrap().passed());

    // A pole through the same point, floor to ceiling, is named the same way.
    let mut pole = p.clone();
    let ws = pole.scene.workspace;
    let pole_shape = Shape3::Cylinder { center: [centre[0], centre[1]], radius: 0.2, z: [ws[2], ws[5]] };
    pole.scene.obstacles.push(Obstacle3 { shape: pole_shape, time_window: None });
    let r = check_spatial_plan(&pole, &no_runs()).unwrap();
    let named = format!("meets obstacle {}", pole.scene.obstacles.len() - 1);
    assert!(r.problems.iter().any(|m| m.contains(&named)), "{:?}", r.problems);
}

#[test]
fn a_final_funnel_outside_the_goal_is_named() {
    let p = solve("quadrotor", 10);
    // The goal moved 3 m up, away from the final reference (still inside the workspace).
    let mut moved = p.clone();
    let Shape3::Box(g) = &mut moved.scene.goal else { panic!("a box goal") };
    let up = (moved.scene.workspace[5] - g[5]).min(3.0);
    assert!(up > 1.0, "room above the goal: {up}");
    g[2] += up;
    g[5] += up;
    let r = check_spatial_plan(&moved, &CheckOptions { trials: 8, ..CheckOptions::default() }).unwrap();
    assert!(!r.passed());
    assert!(r.problems.iter().any(|m| m.contains("not inside the goal")), "{:?}", r.problems);
    assert_eq!(r.goal_misses, 8, "{r:?}");

    // The final state moved away from the goal: the stored reference is no longer the model's
    // solution, and the final funnel is outside the goal.
    let mut away = p.clone();
    let last = away.segments.last_mut().unwrap();
    last.states.last_mut().unwrap()[2] += 2.0;
    let r = check_spatial_plan(&away, &no_runs()).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("not inside the goal")), "{:?}", r.problems);
    assert!(r.problems.iter().any(|m| m.contains("not the reference model's solution")), "{:?}", r.problems);
}

#[test]
fn a_reference_outside_its_region_is_inadmissible() {
    for robot in ["quadrotor", "airplane"] {
        let p = solve(robot, 1);
        // An input past its bound (the quadrotor's a_x ≤ 1.5, the airplane's turn rate ≤ 1).
        let mut fast = p.clone();
        let s = fast.segments.len() / 2;
        fast.segments[s].inputs[0][0] = 5.0;
        let r = check_spatial_plan(&fast, &no_runs()).unwrap();
        assert!(r.problems.iter().any(|m| m.contains("leaves generator")), "{robot}: {:?}", r.problems);

        // The region narrowed: the first bound (the quadrotor's v_x, the airplane's airspeed)
        // pinned to a point the reference leaves.
        let mut v = serde_json::to_value(&p.generators[0]).unwrap();
        let b = &mut v["region"]["bounds"][0];
        let pin = if robot == "quadrotor" { 0.0 } else { 4.0 };
        b["lower"] = serde_json::json!([pin]);
        b["upper"] = serde_json::json!([pin]);
        let narrowed: FunnelGenerator = serde_json::from_value(v).unwrap();
        // Without a fresh seal the edit is refused, naming the generator and the field.
        let mut edited = p.clone();
        edited.generators[0] = narrowed.clone();
        match check_spatial_plan(&edited, &no_runs()) {
            Err(e @ PlanError::Generator { index: 0, .. }) => {
                assert!(e.to_string().contains("region"), "{robot}: {e}")
            }
            other => panic!("{robot}: {other:?}"),
        }
        // Sealed again, the reference is found outside it.
        let mut resealed = narrowed;
        resealed.seal();
        edited.generators[0] = resealed;
        let r = check_spatial_plan(&edited, &no_runs()).unwrap();
        assert!(!r.passed());
        assert!(r.problems.iter().any(|m| m.contains("leaves generator")), "{robot}: {:?}", r.problems);
    }
}

#[test]
fn bad_input_is_refused_naming_it() {
    let p = solve("quadrotor", 10);
    // A start of another length than the system's states.
    let mut short = p.clone();
    short.start.pop();
    assert!(matches!(check_spatial_plan(&short, &no_runs()), Err(PlanError::Inconsistent { .. })));
    // A state of the wrong length, a non-finite input.
    let mut wrong = p.clone();
    wrong.segments[0].states[1].push(0.0);
    assert!(matches!(check_spatial_plan(&wrong, &no_runs()), Err(PlanError::Inconsistent { segment: Some(0), .. })));
    let mut nan = p.clone();
    nan.segments[0].inputs[0][1] = f64::NAN;
    assert!(matches!(check_spatial_plan(&nan, &no_runs()), Err(PlanError::Inconsistent { segment: Some(0), .. })));
    // A simulation step that is not positive.
    let opts = CheckOptions { dt: f64::NAN, ..CheckOptions::default() };
    assert!(matches!(check_spatial_plan(&p, &opts), Err(PlanError::Options(_))));
    // A planar reader refuses the plan's file, naming its dimension.
    let e = funnel_rrt::Plan::from_json(&p.to_json()).unwrap_err();
    assert!(e.to_string().contains("workspace of 6"), "{e}");
}
