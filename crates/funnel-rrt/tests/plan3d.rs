//! The funnel-tree RRT in space: the flying robots (examples/robots/quadrotor.toml and
//! airplane.toml, their generators in tests/fixtures/robots/) through their 3D forests
//! (examples/scenes/robots/*_forest3d.json: poles, a wall with one window, floating spheres).
//! Every seed plans; each plan starts at the start, passes the wall through its window, ends
//! with its funnel inside the goal box, keeps every sample's funnel off every obstacle and
//! inside the workspace (an ellipsoid test of our own, not the planner's), and the same seed
//! gives the same plan. The plans' independent re-check is tests/check3d.rs.
//!
//! Run: `cargo test --profile ci -p funnel-rrt --test plan3d`

use funnel_core::FunnelGenerator;
use funnel_rrt::collision::{inside_shape3, intersects_shape3};
use funnel_rrt::scene::{AnyScene, Shape3};
use funnel_rrt::section3::SpatialSection;
use funnel_rrt::{plan, PlannerOptions, Problem, ProblemOptions, SpatialPlan, SpatialProblem};

fn problem(robot: &str) -> SpatialProblem {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let text = std::fs::read_to_string(format!("{root}/examples/scenes/robots/{robot}_forest3d.json")).unwrap();
    let AnyScene::Spatial(scene) = AnyScene::from_json(&text).unwrap() else { panic!("{robot}: a 3D scene") };
    let g = FunnelGenerator::load(std::path::Path::new(&format!("{root}/tests/fixtures/robots/{robot}.json"))).unwrap();
    Problem::new(scene, vec![g], ProblemOptions::default()).unwrap()
}

/// The plan's funnel at every sample: inside the workspace, off every obstacle, the last one
/// inside the goal; the reference crosses the wall's plane inside the window.
fn assert_sound(robot: &str, seed: u64, problem: &SpatialProblem, p: &SpatialPlan) {
    let system = p.system().unwrap();
    let section = SpatialSection::new(&p.generators[0], &system).unwrap();
    let pos = section.space().position;
    let ws = Shape3::Box(p.scene.workspace);
    let mut last = None;
    let mut crossed = false;
    let mut prev: Option<[f64; 3]> = None;
    // The wall stands at x = 25 m (×3 for the airplane: scripts/make_forest3d.py).
    let wall = if robot == "airplane" { 75.0 } else { 25.0 };
    for (_, k, j) in p.samples() {
        let xr = &p.segments[k].states[j];
        let e = section.at(0.0, xr).unwrap();
        assert!(inside_shape3(&e, &ws), "{robot} seed {seed}: sample {k}/{j} leaves the workspace");
        for (i, o) in p.scene.obstacles.iter().enumerate() {
            assert!(!intersects_shape3(&e, &o.shape), "{robot} seed {seed}: sample {k}/{j} meets obstacle {i}");
        }
        let q = [xr[pos[0]], xr[pos[1]], xr[pos[2]]];
        if let Some(a) = prev {
            crossed |= a[0] < wall && q[0] >= wall;
        }
        prev = Some(q);
        last = Some(e);
    }
    assert!(crossed, "{robot} seed {seed}: the reference never passes the wall");
    assert!(inside_shape3(&last.unwrap(), &p.scene.goal), "{robot} seed {seed}: the last funnel is not in the goal");
    let x0 = &p.segments[0].states[0];
    assert_eq!(x0, &problem.start_reference, "{robot} seed {seed}: the plan starts at the start reference");
}

#[test]
fn the_flying_robots_plan_through_their_forests_on_every_seed() {
    for robot in ["quadrotor", "airplane"] {
        let problem = problem(robot);
        for seed in 1..=20 {
            let o = plan(&problem, &PlannerOptions { seed, ..PlannerOptions::default() }).unwrap();
            let p = o.plan.unwrap_or_else(|| panic!("{robot} seed {seed}: no plan: {:?}", o.failure));
            assert_sound(robot, seed, &problem, &p);
            if seed == 1 {
                let again =
                    plan(&problem, &PlannerOptions { seed, ..PlannerOptions::default() }).unwrap().plan.unwrap();
                let strip = |p: &SpatialPlan| SpatialPlan { stats: Default::default(), ..p.clone() };
                assert_eq!(strip(&p), strip(&again), "{robot}: the same seed gives the same plan");
            }
        }
    }
}

#[test]
fn a_3d_plan_file_round_trips_and_a_planar_reader_refuses_it_by_name() {
    let problem = problem("quadrotor");
    let p = plan(&problem, &PlannerOptions { seed: 3, ..PlannerOptions::default() }).unwrap().plan.unwrap();
    let text = p.to_json();
    match funnel_rrt::AnyPlan::from_json(&text).unwrap() {
        funnel_rrt::AnyPlan::Spatial(q) => assert_eq!(q, p),
        funnel_rrt::AnyPlan::Planar(_) => panic!("read as a planar plan"),
    }
    let e = funnel_rrt::Plan::from_json(&text).unwrap_err().to_string();
    assert!(e.contains("6 numbers") && e.contains("2D"), "{e}");
}

#[test]
fn without_the_lead_the_rrt_still_plans_in_space() {
    // The lead only biases targets: the search without it is the plain RRT, slower through
    // the window but complete all the same.
    let problem = problem("quadrotor");
    let o = plan(&problem, &PlannerOptions { seed: 2, lead_bias: Some(0.0), time_limit: 60.0, ..Default::default() })
        .unwrap();
    let p = o.plan.unwrap_or_else(|| panic!("no plan without the lead: {:?}", o.failure));
    assert_sound("quadrotor", 2, &problem, &p);
}
