//! The collision layer in space: ellipsoid-against-shape tests per second, and the broad phase
//! on the airplane's 3D forest.
//!
//! `ellipsoid_vs/*`: one iteration is a pass over 4096 pre-generated ellipsoid/shape pairs
//! (about half in contact; semi-axes with ratios up to 1e2, random rotations), so the
//! throughput is tests per second:
//! - `box`: `intersects_box3` (closed form over the faces the centre lies beyond);
//! - `sphere`: `intersects_sphere` (the secular equation of the whitened pair);
//! - `cylinder`: `intersects_cylinder` (GJK proposes a direction, a separating plane proves a
//!   miss);
//! - `convex_8`: `intersects_convex` on hulls of 8 points (the same).
//!
//! `obstacle_index3/first_contact`: one iteration is 4096 queries of
//! `ObstacleIndex3::first_contact` on examples/scenes/robots/airplane_forest3d.json (132
//! obstacles: 120 poles, the wall's 4 boxes, 8 spheres), each an ellipsoid of the airplane's
//! funnel size (semi-axes 0.3–1.2 m) at a uniform point of the workspace.
//!
//! Run: `cargo bench --bench collision3d`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use funnel_rrt::collision::{
    intersects_box3, intersects_convex, intersects_cylinder, intersects_sphere, Ellipsoid, ObstacleIndex3,
};
use funnel_rrt::scene::{AnyScene, SpatialScene};
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

const PAIRS: usize = 4096;

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.gen_range(lo.ln()..hi.ln()).exp()
}

/// A random rotation (the axes of a random orthonormal frame, Gram–Schmidt of Gaussian-ish
/// vectors).
fn rotation(rng: &mut ChaCha8Rng) -> [[f64; 3]; 3] {
    let mut v = || [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0f64)];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        [a[0] / n, a[1] / n, a[2] / n]
    };
    let x = unit(v());
    let y0 = v();
    let d = dot(x, y0);
    let y = unit([y0[0] - d * x[0], y0[1] - d * x[1], y0[2] - d * x[2]]);
    let z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
    [x, y, z]
}

/// A random ellipsoid centred at `c`: largest semi-axis in `[lo, hi]`, ratios up to 1e2.
fn ellipsoid(rng: &mut ChaCha8Rng, c: [f64; 3], lo: f64, hi: f64) -> Ellipsoid {
    let a = log_uniform(rng, lo, hi);
    let b = a / log_uniform(rng, 1.0, 1e2);
    let s = b / log_uniform(rng, 1.0, 10.0);
    let axes = rotation(rng);
    Ellipsoid::from_axes(c, [a, b.max(s), s.min(b)], axes).expect("positive definite")
}

/// A point at `0..1.6` times `reach` from `c` in a random direction.
fn near(rng: &mut ChaCha8Rng, c: [f64; 3], reach: f64) -> [f64; 3] {
    let d = rotation(rng)[0];
    let r = rng.gen_range(0.0..1.6) * reach;
    [c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2]]
}

fn forest() -> SpatialScene {
    let path = format!("{}/examples/scenes/robots/airplane_forest3d.json", env!("CARGO_MANIFEST_DIR"));
    match AnyScene::from_json(&std::fs::read_to_string(path).unwrap()).unwrap() {
        AnyScene::Spatial(s) => s,
        AnyScene::Planar(_) => panic!("a 3D scene"),
    }
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut g = c.benchmark_group("ellipsoid_vs");
    g.throughput(Throughput::Elements(PAIRS as u64));
    let origin = [0.0; 3];
    let boxes: Vec<(Ellipsoid, [f64; 6])> = (0..PAIRS)
        .map(|_| {
            let e = ellipsoid(&mut rng, origin, 0.05, 2.0);
            let h =
                [log_uniform(&mut rng, 0.02, 2.0), log_uniform(&mut rng, 0.02, 2.0), log_uniform(&mut rng, 0.02, 2.0)];
            let m = near(&mut rng, origin, e.semi_axes()[0] + h[0].max(h[1]).max(h[2]));
            (e, [m[0] - h[0], m[1] - h[1], m[2] - h[2], m[0] + h[0], m[1] + h[1], m[2] + h[2]])
        })
        .collect();
    g.bench_function("box", |b| b.iter(|| boxes.iter().filter(|(e, bx)| intersects_box3(e, black_box(bx))).count()));
    let spheres: Vec<(Ellipsoid, [f64; 3], f64)> = (0..PAIRS)
        .map(|_| {
            let e = ellipsoid(&mut rng, origin, 0.05, 2.0);
            let r = log_uniform(&mut rng, 0.02, 2.0);
            (e, near(&mut rng, origin, e.semi_axes()[0] + r), r)
        })
        .collect();
    g.bench_function("sphere", |b| {
        b.iter(|| spheres.iter().filter(|(e, c, r)| intersects_sphere(e, black_box(*c), *r)).count())
    });
    let cylinders: Vec<(Ellipsoid, [f64; 2], f64, [f64; 2])> = (0..PAIRS)
        .map(|_| {
            let e = ellipsoid(&mut rng, origin, 0.05, 2.0);
            let r = log_uniform(&mut rng, 0.02, 1.0);
            let hz = log_uniform(&mut rng, 0.1, 3.0);
            let m = near(&mut rng, origin, e.semi_axes()[0] + r.max(hz));
            (e, [m[0], m[1]], r, [m[2] - hz, m[2] + hz])
        })
        .collect();
    g.bench_function("cylinder", |b| {
        b.iter(|| cylinders.iter().filter(|(e, c, r, z)| intersects_cylinder(e, black_box(*c), *r, *z)).count())
    });
    let hulls: Vec<(Ellipsoid, Vec<[f64; 3]>)> = (0..PAIRS)
        .map(|_| {
            let e = ellipsoid(&mut rng, origin, 0.05, 2.0);
            let r = log_uniform(&mut rng, 0.05, 1.5);
            let m = near(&mut rng, origin, e.semi_axes()[0] + r);
            let pts = (0..8)
                .map(|_| {
                    let d = rotation(&mut rng)[0];
                    [m[0] + r * d[0], m[1] + r * d[1], m[2] + r * d[2]]
                })
                .collect();
            (e, pts)
        })
        .collect();
    g.bench_function("convex_8", |b| {
        b.iter(|| hulls.iter().filter(|(e, p)| intersects_convex(e, black_box(p))).count())
    });
    g.finish();

    let scene = forest();
    let index = ObstacleIndex3::new(&scene.obstacles);
    let w = scene.workspace;
    let queries: Vec<Ellipsoid> = (0..PAIRS)
        .map(|_| {
            let c = [rng.gen_range(w[0]..w[3]), rng.gen_range(w[1]..w[4]), rng.gen_range(w[2]..w[5])];
            ellipsoid(&mut rng, c, 0.3, 1.2)
        })
        .collect();
    let mut checks = 0u64;
    let hits = queries.iter().filter(|e| index.first_contact(e, [0.0, 0.0], &mut checks).is_some()).count();
    println!(
        "obstacle_index3: {hits} of {PAIRS} queries meet an obstacle, {:.2} narrow-phase tests per query",
        checks as f64 / PAIRS as f64
    );
    let mut g = c.benchmark_group("obstacle_index3");
    g.throughput(Throughput::Elements(PAIRS as u64));
    g.bench_function("first_contact", |b| {
        b.iter(|| {
            let mut checks = 0u64;
            queries.iter().filter(|e| index.first_contact(black_box(e), [0.0, 0.0], &mut checks).is_some()).count()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
