//! Planning with the funnel-tree RRT on the example scenes, with the vehicle generator of
//! tests/fixtures/bicycle.json (the output of `funnel synth examples/bicycle.toml`), and the
//! example robots (examples/robots/, their generators in tests/fixtures/robots/) in their
//! slalom and forest (examples/scenes/robots/).
//!
//! `reach_avoid/100_seeds`: one iteration plans the reach-avoid scene for the seeds 1..=100
//! (time per plan = the figure / 100). `forest/10_seeds`: the 1200-obstacle scene, seeds 1..=10.
//! `ROBOT_SCENE/20_seeds`: seeds 1..=20 (time per plan = the figure / 20); among them the
//! flying robots in their 3D forests (`quadrotor_forest3d`, `airplane_forest3d`).
//! Run: `cargo bench --bench planning`. Numbers: docs/BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::FunnelGenerator;
use funnel_rrt::geometry::Geometry;
use funnel_rrt::{plan, AnyScene, PlannerOptions, Problem, ProblemOptions, Scene, SpatialProblem};
use std::path::Path;

fn problem(scene: &str) -> Problem {
    problem_with(scene, "tests/fixtures/bicycle.json")
}

fn problem_with(scene: &str, generator: &str) -> Problem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let g = FunnelGenerator::load(&root.join(generator)).expect("the generator fixture");
    let text = std::fs::read_to_string(root.join(scene)).expect("the scene");
    Problem::new(Scene::from_json(&text).expect("a valid scene"), vec![g], ProblemOptions::default())
        .expect("a valid problem")
}

fn spatial_problem(robot: &str) -> SpatialProblem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let g = FunnelGenerator::load(&root.join(format!("tests/fixtures/robots/{robot}.json"))).expect("the generator");
    let text =
        std::fs::read_to_string(root.join(format!("examples/scenes/robots/{robot}_forest3d.json"))).expect("the scene");
    let AnyScene::Spatial(scene) = AnyScene::from_json(&text).expect("a valid scene") else { panic!("a 3D scene") };
    Problem::new(scene, vec![g], ProblemOptions::default()).expect("a valid problem")
}

fn plan_seeds<G: Geometry>(p: &Problem<G>, seeds: std::ops::RangeInclusive<u64>) -> usize {
    seeds
        .filter(|&seed| {
            plan(p, &PlannerOptions { seed, ..PlannerOptions::default() }).expect("options are valid").plan.is_some()
        })
        .count()
}

fn bench(c: &mut Criterion) {
    let reach = problem("examples/scenes/reach_avoid.json");
    let forest = problem("examples/scenes/forest.json");
    let mut g = c.benchmark_group("planning");
    g.sample_size(10);
    g.bench_function("reach_avoid/100_seeds", |b| b.iter(|| assert_eq!(plan_seeds(&reach, 1..=100), 100)));
    g.bench_function("forest/10_seeds", |b| b.iter(|| plan_seeds(&forest, 1..=10)));
    for robot in ["unicycle", "unicycle_y", "point_robot", "steering_car"] {
        for kind in ["slalom", "forest"] {
            let p = problem_with(
                &format!("examples/scenes/robots/{robot}_{kind}.json"),
                &format!("tests/fixtures/robots/{robot}.json"),
            );
            g.bench_function(format!("{robot}_{kind}/20_seeds"), |b| b.iter(|| assert_eq!(plan_seeds(&p, 1..=20), 20)));
        }
    }
    for robot in ["quadrotor", "airplane"] {
        let p = spatial_problem(robot);
        g.bench_function(format!("{robot}_forest3d/20_seeds"), |b| b.iter(|| assert_eq!(plan_seeds(&p, 1..=20), 20)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
