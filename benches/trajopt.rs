//! Trajectory optimisation of the pendulum's evasive manoeuvre (examples/scenes/
//! pendulum_evasive.json) with the generators of tests/fixtures/pendulum_theta05_dwell.json and
//! pendulum_theta09_dwell.json (with their certified shells).
//!
//! `evasive/one_qp`: one schedule (the sequence 0.5 → 0.9 → 0.5 at the switch steps the search
//! finds): building and solving one Clarabel QP (161 states, 160 inputs, the dwell windows) and
//! re-checking it, with the level rule at both joints.
//! `evasive/switch_times`: the switch-time search for that sequence (coarse grid, then refined).
//! `evasive/sequences`: every sequence of up to three stretches over the two generators.
//! Run: `cargo bench --bench trajopt`.

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::FunnelGenerator;
use funnel_rrt::{search_sequences, search_switch_times, Scene, TrajoptOptions, TrajoptProblem, TrajoptStatus};
use std::path::Path;

fn problem() -> TrajoptProblem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gens = ["pendulum_theta05_dwell.json", "pendulum_theta09_dwell.json"]
        .iter()
        .map(|f| FunnelGenerator::load(&root.join("tests/fixtures").join(f)).expect("the pendulum fixtures"))
        .collect();
    let text = std::fs::read_to_string(root.join("examples/scenes/pendulum_evasive.json")).expect("the scene");
    TrajoptProblem::new(Scene::from_json(&text).expect("a valid scene"), gens, &TrajoptOptions::default())
        .expect("a valid problem")
}

fn bench(c: &mut Criterion) {
    let p = problem();
    let opts = TrajoptOptions::default();
    let schedule = search_switch_times(&p, &[0, 1, 0], &opts).best.expect("feasible").schedule;
    let mut g = c.benchmark_group("trajopt");
    g.bench_function("evasive/one_qp", |b| {
        b.iter(|| assert_eq!(p.solve(&schedule, &opts).status, TrajoptStatus::Solved))
    });
    g.sample_size(10);
    g.bench_function("evasive/switch_times", |b| {
        b.iter(|| assert!(search_switch_times(&p, &[0, 1, 0], &opts).best.is_some()))
    });
    g.bench_function("evasive/sequences", |b| {
        b.iter(|| assert!(search_sequences(&p, 3, &opts).unwrap().best.is_some()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
