//! The waypoint planner with backward chaining (`funnel_rrt::planner::waypoints`), whole plans:
//!
//! `waypoints/uturn`: the U-turn (examples/scenes/uturn.json) with the accelerating,
//! manoeuvring and stopping generators of tests/fixtures — three legs, the accelerating one
//! placed at its admissible clocks, every leg scored by its entry level — then the plan's
//! re-check without runs.
//! `waypoints/reach_avoid`: the reach-avoid scene with four waypoints
//! (examples/scenes/reach_avoid_waypoints.json) with the manoeuvring generator, headings free
//! at three waypoints, collision-aware local steps.
//! Run: `cargo bench --bench waypoints`.

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::FunnelGenerator;
use funnel_rrt::planner::waypoints::{plan_waypoints, WaypointOptions};
use funnel_rrt::Scene;
use std::path::Path;

fn load(files: &[&str], scene: &str) -> (Scene, Vec<FunnelGenerator>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gens = files
        .iter()
        .map(|f| FunnelGenerator::load(&root.join("tests/fixtures").join(f)).expect("the vehicle fixtures"))
        .collect();
    let text = std::fs::read_to_string(root.join("examples/scenes").join(scene)).expect("the scene");
    (Scene::from_json(&text).expect("a valid scene"), gens)
}

fn bench(c: &mut Criterion) {
    let opts = WaypointOptions::default();
    let mut g = c.benchmark_group("waypoints");
    let (uturn, gens) = load(&["bicycle_accelerating.json", "bicycle.json", "bicycle_stopping.json"], "uturn.json");
    g.bench_function("uturn", |b| b.iter(|| assert!(plan_waypoints(&uturn, &gens, &opts).unwrap().certified)));
    g.sample_size(20);
    let (ra, gens) = load(&["bicycle.json"], "reach_avoid_waypoints.json");
    g.bench_function("reach_avoid", |b| b.iter(|| assert!(plan_waypoints(&ra, &gens, &opts).unwrap().certified)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
