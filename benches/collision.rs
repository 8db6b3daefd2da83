//! The collision layer: ellipse-against-box tests per second, closed form against parry's GJK,
//! and the broad phase on a 1000-obstacle scene.
//!
//! `ellipse_vs_box/*`: one iteration is a pass over 4096 pre-generated ellipse/box pairs (about
//! half of them in contact; thin ellipses with axis ratios up to 1e3, random rotations), so the
//! reported throughput is tests per second.
//! - `closed_form`: `intersects_box` (the whitened parallelogram, at most two edges measured);
//! - `parry_intersection_test`: `intersects_box_gjk`, parry's `query::intersection_test` of a
//!   unit ball against the `ConvexPolygon` of the whitened corners (built per test);
//! - `parry_gjk_support_map`: `intersects_box_gjk_support_map`, parry's GJK on the same pair
//!   with the corners as a stack-allocated support map (GJK alone, no polygon construction).
//!
//! `obstacle_index/first_contact`: one iteration is 4096 queries of `ObstacleIndex::first_contact`
//! on 1000 obstacles (boxes, polygons, discs, a quarter with time windows) spread over a
//! 100 × 100 workspace; the throughput is queries per second.
//!
//! Run: `cargo bench --bench collision`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use funnel_rrt::collision::{
    intersects_box, intersects_box_gjk, intersects_box_gjk_support_map, intersects_disc, intersects_polygon, Ellipse,
    ObstacleIndex,
};
use funnel_rrt::{Obstacle, Shape};
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

const PAIRS: usize = 4096;

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.gen_range(lo.ln()..hi.ln()).exp()
}

/// A random ellipse centred in `[−half, half]²`: major semi-axis in `[0.05, 2]`, axis ratio up
/// to 1e3, any rotation.
fn ellipse(rng: &mut ChaCha8Rng, half: f64) -> Ellipse {
    let c = [rng.gen_range(-half..half), rng.gen_range(-half..half)];
    let a = log_uniform(rng, 0.05, 2.0);
    let b = a / log_uniform(rng, 1.0, 1e3);
    let (s, co) = rng.gen_range(0.0..PI).sin_cos();
    let s01 = (a * a - b * b) * co * s;
    let shape = [[a * a * co * co + b * b * s * s, s01], [s01, a * a * s * s + b * b * co * co]];
    Ellipse::new(c, shape).expect("positive definite")
}

/// Ellipse/box pairs, the box centred at a random distance of up to 1.6 times the sum of the
/// sizes: about half in contact, most of the rest with overlapping AABBs.
fn pairs(rng: &mut ChaCha8Rng) -> Vec<(Ellipse, [f64; 4])> {
    (0..PAIRS)
        .map(|_| {
            let e = ellipse(rng, 5.0);
            let (hw, hh) = (log_uniform(rng, 0.02, 2.0), log_uniform(rng, 0.02, 2.0));
            let (a, _, _) = e.principal_axes();
            let (d, t) = (rng.gen_range(0.0..1.6) * (a + hw.max(hh)), rng.gen_range(0.0..TAU));
            let m = [e.center()[0] + d * t.cos(), e.center()[1] + d * t.sin()];
            (e, [m[0] - hw, m[1] - hh, m[0] + hw, m[1] + hh])
        })
        .collect()
}

fn scene(rng: &mut ChaCha8Rng) -> Vec<Obstacle> {
    (0..1000)
        .map(|_| {
            let m = [rng.gen_range(-50.0..50.0), rng.gen_range(-50.0..50.0)];
            let size = log_uniform(rng, 0.05, 1.5);
            let shape = match rng.gen_range(0..3) {
                0 => Shape::Box([m[0] - size, m[1] - 0.5 * size, m[0] + size, m[1] + 0.5 * size]),
                1 => {
                    let n = rng.gen_range(3..9);
                    let off = rng.gen_range(0.0..TAU);
                    Shape::Polygon(
                        (0..n)
                            .map(|k| {
                                let t = off + k as f64 * TAU / n as f64;
                                [m[0] + size * t.cos(), m[1] + 0.6 * size * t.sin()]
                            })
                            .collect(),
                    )
                }
                _ => Shape::Disc { center: m, radius: size },
            };
            let time_window = rng.gen_bool(0.25).then(|| {
                let t0 = rng.gen_range(0.0..10.0);
                [t0, t0 + rng.gen_range(0.0..3.0)]
            });
            Obstacle { shape, time_window }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let pairs = pairs(&mut rng);
    let hits = pairs.iter().filter(|(e, b)| intersects_box(e, b)).count();
    eprintln!("ellipse_vs_box: {hits} of {PAIRS} pairs in contact");

    let mut g = c.benchmark_group("ellipse_vs_box");
    g.throughput(Throughput::Elements(PAIRS as u64));
    g.bench_function("closed_form", |b| {
        b.iter(|| pairs.iter().filter(|(e, bx)| intersects_box(black_box(e), black_box(bx))).count())
    });
    g.bench_function("parry_intersection_test", |b| {
        b.iter(|| pairs.iter().filter(|(e, bx)| intersects_box_gjk(black_box(e), black_box(bx))).count())
    });
    g.bench_function("parry_gjk_support_map", |b| {
        b.iter(|| pairs.iter().filter(|(e, bx)| intersects_box_gjk_support_map(black_box(e), black_box(bx))).count())
    });
    g.finish();

    // The other two narrow-phase tests on the same geometry, for scale: the box as a polygon,
    // and the disc inscribed in the box.
    let polygons: Vec<(Ellipse, [[f64; 2]; 4])> =
        pairs.iter().map(|(e, b)| (*e, [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]])).collect();
    let discs: Vec<(Ellipse, [f64; 2], f64)> = pairs
        .iter()
        .map(|(e, b)| (*e, [0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3])], 0.5 * (b[2] - b[0]).min(b[3] - b[1])))
        .collect();
    let mut g = c.benchmark_group("ellipse_vs_other");
    g.throughput(Throughput::Elements(PAIRS as u64));
    g.bench_function("polygon_4", |b| {
        b.iter(|| polygons.iter().filter(|(e, v)| intersects_polygon(black_box(e), black_box(v))).count())
    });
    g.bench_function("disc", |b| {
        b.iter(|| discs.iter().filter(|(e, p, r)| intersects_disc(black_box(e), *p, *r)).count())
    });
    g.finish();

    let index = ObstacleIndex::new(&scene(&mut rng));
    let queries: Vec<(Ellipse, [f64; 2])> = (0..PAIRS)
        .map(|_| {
            let e = ellipse(&mut rng, 50.0);
            let t0 = rng.gen_range(0.0..10.0);
            (e, [t0, t0 + 0.1])
        })
        .collect();
    let mut checks = 0u64;
    let contacts = queries.iter().filter(|(e, w)| index.first_contact(e, *w, &mut checks).is_some()).count();
    eprintln!(
        "obstacle_index: {contacts} of {PAIRS} queries in contact, {:.2} narrow-phase tests per query",
        checks as f64 / PAIRS as f64
    );
    let mut g = c.benchmark_group("obstacle_index");
    g.throughput(Throughput::Elements(PAIRS as u64));
    g.bench_function("first_contact", |b| {
        b.iter(|| {
            let mut checks = 0u64;
            queries.iter().filter(|(e, w)| index.first_contact(black_box(e), *w, &mut checks).is_some()).count()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
