//! The collision layer against independent oracles, on a million random pairs.
//!
//! The oracles share no code with the library's whitening map or root finder:
//!
//! - box and polygon: `Σ⁻¹` by the 2×2 inverse formula, the centre-in-polygon test by edge
//!   cross products in the original coordinates, and on each edge `v + s e`, `s ∈ [0, 1]`, the
//!   minimum of the quadratic `(v + s e − c)ᵀ Σ⁻¹ (v + s e − c)` (its vertex clamped to the
//!   segment). The polygon meets the ellipse iff the centre is inside or that minimum is ≤ 1.
//! - disc: the ellipse's boundary sampled from its generating parameters
//!   `c + R(φ)(a cos θ, b sin θ)` at 4096 angles. The arc between two samples, `Δθ` apart, is
//!   the image of a unit-circle arc under `R(φ) diag(a, b)`, so it lies within
//!   `a (1 − cos(Δθ/2))` of its chord: `dist(p, chord) − a (1 − cos(Δθ/2))` bounds the distance
//!   to the arc from below, any sample from above. Every arc whose lower bound could hold the
//!   minimum is resampled 64 times finer (bound error `≈ a Δθ² / 8`: 7e-11 a).
//!
//! A pair counts as *surely intersecting* or *surely separated* only beyond a margin over the
//! oracle's own error; everything between is "undecided" and not scored. Missed contacts and
//! false positives must both be zero.

use funnel_rrt::collision::{
    inside_shape, intersects_box, intersects_box_gjk, intersects_disc, intersects_polygon, intersects_shape, Ellipse,
    ObstacleIndex,
};
use funnel_rrt::{Obstacle, Shape};
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::{PI, TAU};

/// The system allocator, counting the allocations of each thread (the test threads run in
/// parallel; each counts its own).
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// const-initialised thread-local `Cell` without destructor, which does not allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(|n| n.get())
}

/// Random pairs per shape (three shapes: just over a million in all).
const PAIRS_PER_SHAPE: usize = 340_000;
/// Constructed tangent configurations per shape (each also tried pushed in and pulled out).
const TANGENT_PER_SHAPE: usize = 20_000;

/// An ellipse with its generating parameters (the oracle's ground truth).
#[derive(Clone, Copy, Debug)]
struct Sample {
    c: [f64; 2],
    a: f64,
    b: f64,
    phi: f64,
    e: Ellipse,
}

impl Sample {
    fn new(c: [f64; 2], a: f64, b: f64, phi: f64) -> Self {
        let (s, co) = phi.sin_cos();
        let s00 = a * a * co * co + b * b * s * s;
        let s11 = a * a * s * s + b * b * co * co;
        let s01 = (a * a - b * b) * co * s;
        let e = Ellipse::new(c, [[s00, s01], [s01, s11]]).expect("positive definite");
        Self { c, a, b, phi, e }
    }

    fn random(rng: &mut ChaCha8Rng) -> Self {
        let c = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
        let a = log_uniform(rng, 0.05, 2.0);
        let ratio = log_uniform(rng, 1.0, 1e3);
        Self::new(c, a, a / ratio, rng.gen_range(0.0..PI))
    }

    /// The boundary point at parameter `theta` and the outward unit normal there.
    fn boundary(&self, theta: f64) -> ([f64; 2], [f64; 2]) {
        let (s, co) = self.phi.sin_cos();
        let (x, y) = (self.a * theta.cos(), self.b * theta.sin());
        let (nx, ny) = (theta.cos() / self.a, theta.sin() / self.b);
        let len = nx.hypot(ny);
        let p = [self.c[0] + co * x - s * y, self.c[1] + s * x + co * y];
        (p, [(co * nx - s * ny) / len, (s * nx + co * ny) / len])
    }
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (rng.gen_range(lo.ln()..hi.ln())).exp()
}

/// `Σ⁻¹` by the 2×2 inverse formula, from the ellipse's stored `Σ`.
fn inverse_shape(e: &Ellipse) -> [[f64; 2]; 2] {
    let [[s00, s01], [_, s11]] = e.shape();
    let det = s00 * s11 - s01 * s01;
    [[s11 / det, -s01 / det], [-s01 / det, s00 / det]]
}

fn quad(p: &[[f64; 2]; 2], d: [f64; 2], f: [f64; 2]) -> f64 {
    d[0] * (p[0][0] * f[0] + p[0][1] * f[1]) + d[1] * (p[1][0] * f[0] + p[1][1] * f[1])
}

/// The oracle's verdict on one pair.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Verdict {
    Intersecting,
    Separated,
    Undecided,
}

/// Box or polygon (counter-clockwise): the minimum of the level function over the polygon.
fn polygon_min_level(e: &Ellipse, vertices: &[[f64; 2]]) -> f64 {
    let p = inverse_shape(e);
    let c = e.center();
    let n = vertices.len();
    let inside = (0..n).all(|i| {
        let (v, w) = (vertices[i], vertices[(i + 1) % n]);
        (w[0] - v[0]) * (c[1] - v[1]) - (w[1] - v[1]) * (c[0] - v[0]) >= 0.0
    });
    if inside {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            let (v, w) = (vertices[i], vertices[(i + 1) % n]);
            let edge = [w[0] - v[0], w[1] - v[1]];
            let d = [v[0] - c[0], v[1] - c[1]];
            // level(v + s e) = α s² + 2β s + γ, minimised at s = −β/α clamped to [0, 1].
            let (alpha, beta) = (quad(&p, edge, edge), quad(&p, edge, d));
            let s = (-beta / alpha).clamp(0.0, 1.0);
            let y = [d[0] + s * edge[0], d[1] + s * edge[1]];
            quad(&p, y, y)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Margins on the minimum level (a squared whitened distance): surely intersecting below
/// `1 − 4e-9` (a relative distance margin of 2e-9, beyond the oracle's rounding of ~1e-10),
/// surely separated above `1 + 1e-7`.
fn polygon_verdict(e: &Ellipse, vertices: &[[f64; 2]]) -> Verdict {
    let m = polygon_min_level(e, vertices);
    if m <= 1.0 - 4e-9 {
        Verdict::Intersecting
    } else if m >= 1.0 + 1e-7 {
        Verdict::Separated
    } else {
        Verdict::Undecided
    }
}

fn box_vertices(b: &[f64; 4]) -> [[f64; 2]; 4] {
    [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]]
}

/// The disc oracle: bounds `lo ≤ dist(p, E) ≤ hi` from two levels of boundary samples, with
/// the centre-in-ellipse test by the direct `Σ⁻¹` first.
struct DiscOracle {
    /// `(cos θ, sin θ)` at `θ = 2π k / (COARSE · FINE)`; the coarse samples are every FINE-th.
    table: Vec<(f64, f64)>,
}

const COARSE: usize = 4096;
const FINE: usize = 64;

/// The squared distance from the origin to the segment `[p, q]`.
fn segment_distance2(p: [f64; 2], q: [f64; 2]) -> f64 {
    let e = [q[0] - p[0], q[1] - p[1]];
    let ee = e[0] * e[0] + e[1] * e[1];
    let s = if ee > 0.0 { (-(p[0] * e[0] + p[1] * e[1]) / ee).clamp(0.0, 1.0) } else { 0.0 };
    let (x, y) = (p[0] + s * e[0], p[1] + s * e[1]);
    x * x + y * y
}

impl DiscOracle {
    fn new() -> Self {
        let n = COARSE * FINE;
        Self { table: (0..=n).map(|k| (k as f64 * TAU / n as f64).sin_cos()).map(|(s, c)| (c, s)).collect() }
    }

    /// The arc of parameter length `Δθ` between two samples is the image of a unit-circle arc
    /// under `diag(a, b)` (then a rotation), so it lies within `a (1 − cos(Δθ/2))` of its chord:
    /// `dist(q, chord) − a (1 − cos(Δθ/2)) ≤ dist(q, arc) ≤ dist(q, either sample)`. Arcs whose
    /// lower bound beats the best sample are resampled `FINE` times finer.
    fn verdict(&self, s: &Sample, center: [f64; 2], r: f64, pts: &mut Vec<[f64; 2]>) -> Verdict {
        let p = inverse_shape(&s.e);
        let q = [center[0] - s.c[0], center[1] - s.c[1]];
        let level = quad(&p, q, q);
        if level <= 1.0 - 4e-9 {
            return Verdict::Intersecting;
        }
        let q_len = q[0].hypot(q[1]);
        // Triangle inequality on E ⊆ B(c, a): settles far pairs without sampling.
        let scale = r + s.a + q_len;
        if q_len - s.a > r + 1e-7 * scale {
            return Verdict::Separated;
        }
        let (sp, cp) = s.phi.sin_cos();
        // In the ellipse's own frame, relative to the disc's centre: sample − q rotated by −φ.
        let (u, v) = (cp * q[0] + sp * q[1], -sp * q[0] + cp * q[1]);
        let point = |k: usize| {
            let (c, sn) = self.table[k];
            [s.a * c - u, s.b * sn - v]
        };
        let sagitta = |arcs: usize| s.a * (1.0 - (PI / arcs as f64).cos());
        pts.clear();
        pts.extend((0..=COARSE).map(|k| point(k * FINE)));
        let mut hi2 = pts.iter().map(|x| x[0] * x[0] + x[1] * x[1]).fold(f64::INFINITY, f64::min);
        let coarse_sag = sagitta(COARSE);
        let mut lo = f64::INFINITY;
        for k in 0..COARSE {
            let bound = segment_distance2(pts[k], pts[k + 1]).sqrt() - coarse_sag;
            if bound * bound.abs() > hi2 {
                lo = lo.min(bound);
                continue;
            }
            let fine_sag = sagitta(COARSE * FINE);
            let mut prev = pts[k];
            for j in 1..=FINE {
                let next = point(k * FINE + j);
                hi2 = hi2.min(next[0] * next[0] + next[1] * next[1]);
                lo = lo.min(segment_distance2(prev, next).sqrt() - fine_sag);
                prev = next;
            }
        }
        if hi2.sqrt() <= r - 1e-9 * scale {
            Verdict::Intersecting
        } else if lo > r + 5e-9 * scale {
            Verdict::Separated
        } else {
            Verdict::Undecided
        }
    }
}

/// Per-shape tallies.
#[derive(Default, Debug)]
struct Tally {
    pairs: usize,
    intersecting: usize,
    separated: usize,
    undecided: usize,
    missed: usize,
    false_positive: usize,
    tangent: usize,
    tangent_missed: usize,
    gjk_disagree: usize,
}

impl Tally {
    fn score(&mut self, verdict: Verdict, answer: bool, what: &dyn Fn() -> String) {
        self.pairs += 1;
        match verdict {
            Verdict::Intersecting => {
                self.intersecting += 1;
                if !answer {
                    self.missed += 1;
                    if self.missed <= 5 {
                        eprintln!("MISSED contact: {}", what());
                    }
                }
            }
            Verdict::Separated => {
                self.separated += 1;
                if answer {
                    self.false_positive += 1;
                    if self.false_positive <= 5 {
                        eprintln!("FALSE positive: {}", what());
                    }
                }
            }
            Verdict::Undecided => self.undecided += 1,
        }
    }

    fn tangent(&mut self, answer: bool, what: &dyn Fn() -> String) {
        self.tangent += 1;
        if !answer {
            self.tangent_missed += 1;
            if self.tangent_missed <= 5 {
                eprintln!("MISSED tangent contact: {}", what());
            }
        }
    }
}

/// A point near the ellipse, or anywhere in the scene: where a random obstacle is centred.
fn obstacle_centre(rng: &mut ChaCha8Rng, s: &Sample, size: f64) -> [f64; 2] {
    if rng.gen_bool(0.2) {
        return [rng.gen_range(-8.0..8.0), rng.gen_range(-8.0..8.0)];
    }
    let dir = rng.gen_range(0.0..TAU);
    let dist = rng.gen_range(0.0..1.3) * (s.a + size);
    [s.c[0] + dist * dir.cos(), s.c[1] + dist * dir.sin()]
}

/// A random convex polygon, counter-clockwise, about the origin with size about `size`: a
/// regular polygon under a random anisotropic scaling and rotation, or the convex hull of
/// random points.
fn random_polygon(rng: &mut ChaCha8Rng, size: f64) -> Vec<[f64; 2]> {
    if rng.gen_bool(0.5) {
        let n = rng.gen_range(3..10);
        let (sx, sy) = (size, size * log_uniform(rng, 0.05, 1.0));
        let (sn, c) = rng.gen_range(0.0..TAU).sin_cos();
        let off = rng.gen_range(0.0..TAU);
        (0..n)
            .map(|k| {
                let t = off + k as f64 * TAU / n as f64;
                let (x, y) = (sx * t.cos(), sy * t.sin());
                [c * x - sn * y, sn * x + c * y]
            })
            .collect()
    } else {
        loop {
            let n = rng.gen_range(3..16);
            let pts: Vec<[f64; 2]> = (0..n).map(|_| [rng.gen_range(-size..size), rng.gen_range(-size..size)]).collect();
            let hull = convex_hull(pts);
            if hull.len() >= 3 {
                return hull;
            }
        }
    }
}

/// Andrew's monotone chain; counter-clockwise, collinear points dropped.
fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|p, q| p.partial_cmp(q).expect("finite"));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn rotate(v: [f64; 2], (sn, c): (f64, f64)) -> [f64; 2] {
    [c * v[0] - sn * v[1], sn * v[0] + c * v[1]]
}

/// A box with a corner at `y` lying in the outer half-plane of the normal `n` there.
fn tangent_box(y: [f64; 2], n: [f64; 2], w: f64, h: f64) -> [f64; 4] {
    let (x0, x1) = if n[0] >= 0.0 { (y[0], y[0] + w) } else { (y[0] - w, y[0]) };
    let (y0, y1) = if n[1] >= 0.0 { (y[1], y[1] + h) } else { (y[1] - h, y[1]) };
    [x0, y0, x1, y1]
}

/// The polygon moved so that it touches the boundary point `y` (normal `n`) from outside:
/// along edge `k` at fraction `f` (the edge's outward normal turned onto `−n`), or at vertex
/// `k` (the bisector of its two outward normals turned onto `−n`).
fn tangent_polygon(poly: &[[f64; 2]], y: [f64; 2], n: [f64; 2], k: usize, f: Option<f64>) -> Vec<[f64; 2]> {
    let m = poly.len();
    let outward = |i: usize| {
        let (v, w) = (poly[i], poly[(i + 1) % m]);
        let (ex, ey) = (w[0] - v[0], w[1] - v[1]);
        let len = ex.hypot(ey);
        [ey / len, -ex / len]
    };
    let (anchor, normal) = match f {
        Some(f) => {
            let (v, w) = (poly[k], poly[(k + 1) % m]);
            ([v[0] + f * (w[0] - v[0]), v[1] + f * (w[1] - v[1])], outward(k))
        }
        None => {
            let (n0, n1) = (outward((k + m - 1) % m), outward(k));
            let (bx, by) = (n0[0] + n1[0], n0[1] + n1[1]);
            let len = bx.hypot(by);
            (poly[k], [bx / len, by / len])
        }
    };
    // The rotation taking `normal` to `−n`.
    let target = [-n[0], -n[1]];
    let sn = normal[0] * target[1] - normal[1] * target[0];
    let c = normal[0] * target[0] + normal[1] * target[1];
    poly.iter()
        .map(|&v| {
            let r = rotate([v[0] - anchor[0], v[1] - anchor[1]], (sn, c));
            [r[0] + y[0], r[1] + y[1]]
        })
        .collect()
}

fn shifted(poly: &[[f64; 2]], d: [f64; 2]) -> Vec<[f64; 2]> {
    poly.iter().map(|v| [v[0] + d[0], v[1] + d[1]]).collect()
}

fn report(name: &str, t: &Tally) {
    println!(
        "{name:>8}: {} pairs ({} surely intersecting, {} surely separated, {} undecided): \
         {} missed contacts, {} false positives; {} tangent configurations, {} missed{}",
        t.pairs,
        t.intersecting,
        t.separated,
        t.undecided,
        t.missed,
        t.false_positive,
        t.tangent,
        t.tangent_missed,
        if name == "box" {
            format!("; parry GJK path disagrees with the oracle on {} decided pairs", t.gjk_disagree)
        } else {
            String::new()
        }
    );
}

#[test]
fn a_million_pairs_against_the_oracles() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xc011_1de5);
    let (mut boxes, mut polygons, mut discs) = (Tally::default(), Tally::default(), Tally::default());
    let disc_oracle = DiscOracle::new();
    let mut scratch = Vec::with_capacity(COARSE + 1);

    for _ in 0..PAIRS_PER_SHAPE {
        // Box.
        let s = Sample::random(&mut rng);
        let (hw, hh) = (log_uniform(&mut rng, 0.02, 2.0), log_uniform(&mut rng, 0.02, 2.0));
        let m = obstacle_centre(&mut rng, &s, hw.max(hh));
        let b = [m[0] - hw, m[1] - hh, m[0] + hw, m[1] + hh];
        let verdict = polygon_verdict(&s.e, &box_vertices(&b));
        boxes.score(verdict, intersects_box(&s.e, &b), &|| format!("{s:?} box {b:?}"));
        if verdict != Verdict::Undecided && intersects_box_gjk(&s.e, &b) != (verdict == Verdict::Intersecting) {
            boxes.gjk_disagree += 1;
        }

        // Polygon.
        let s = Sample::random(&mut rng);
        let size = log_uniform(&mut rng, 0.02, 2.0);
        let m = obstacle_centre(&mut rng, &s, size);
        let poly = shifted(&random_polygon(&mut rng, size), m);
        let verdict = polygon_verdict(&s.e, &poly);
        polygons.score(verdict, intersects_polygon(&s.e, &poly), &|| format!("{s:?} polygon {poly:?}"));

        // Disc.
        let s = Sample::random(&mut rng);
        let r = log_uniform(&mut rng, 0.02, 2.0);
        let p = obstacle_centre(&mut rng, &s, r);
        let verdict = disc_oracle.verdict(&s, p, r, &mut scratch);
        discs.score(verdict, intersects_disc(&s.e, p, r), &|| format!("{s:?} disc {p:?} r {r}"));
    }

    // Constructed tangent configurations: exactly tangent (must be reported: the slack is far
    // above the rounding of the construction), then pushed in and pulled out along the normal
    // by a relative 1e-6 of the minor semi-axis and scored by the oracle.
    for _ in 0..TANGENT_PER_SHAPE {
        let s = Sample::random(&mut rng);
        let (y, n) = s.boundary(rng.gen_range(0.0..TAU));
        let delta = 1e-6 * s.b;

        let (w, h) = (log_uniform(&mut rng, 0.02, 2.0), log_uniform(&mut rng, 0.02, 2.0));
        let b = tangent_box(y, n, w, h);
        boxes.tangent(intersects_box(&s.e, &b), &|| format!("{s:?} box {b:?}"));
        for sign in [-1.0, 1.0] {
            let d = [sign * delta * n[0], sign * delta * n[1]];
            let b = [b[0] + d[0], b[1] + d[1], b[2] + d[0], b[3] + d[1]];
            let verdict = polygon_verdict(&s.e, &box_vertices(&b));
            boxes.score(verdict, intersects_box(&s.e, &b), &|| format!("{s:?} box {b:?}"));
        }
        // The box touching the ellipse's AABB from outside at its extreme point in x.
        let [hx, hy] = s.e.half_widths();
        let b = [s.c[0] + hx, s.c[1] - hy - h, s.c[0] + hx + w, s.c[1] + hy + h];
        boxes.tangent(intersects_box(&s.e, &b), &|| format!("{s:?} box {b:?}"));

        let size = log_uniform(&mut rng, 0.02, 2.0);
        let base = random_polygon(&mut rng, size);
        let k = rng.gen_range(0..base.len());
        let at_vertex = rng.gen_bool(0.5);
        let f = (!at_vertex).then(|| rng.gen_range(0.05..0.95));
        let poly = tangent_polygon(&base, y, n, k, f);
        polygons.tangent(intersects_polygon(&s.e, &poly), &|| format!("{s:?} polygon {poly:?}"));
        for sign in [-1.0, 1.0] {
            let poly = shifted(&poly, [sign * delta * n[0], sign * delta * n[1]]);
            let verdict = polygon_verdict(&s.e, &poly);
            polygons.score(verdict, intersects_polygon(&s.e, &poly), &|| format!("{s:?} polygon {poly:?}"));
        }

        let r = log_uniform(&mut rng, 0.02, 2.0);
        let p = [y[0] + r * n[0], y[1] + r * n[1]];
        discs.tangent(intersects_disc(&s.e, p, r), &|| format!("{s:?} disc {p:?} r {r}"));
        // For discs the oracle's margins are relative to r + a + |p − c|: push by 2e-8 of it.
        let delta = 2e-8 * (r + s.a + (p[0] - s.c[0]).hypot(p[1] - s.c[1]));
        for sign in [-1.0, 1.0] {
            let p = [p[0] + sign * delta * n[0], p[1] + sign * delta * n[1]];
            let verdict = disc_oracle.verdict(&s, p, r, &mut scratch);
            discs.score(verdict, intersects_disc(&s.e, p, r), &|| format!("{s:?} disc {p:?} r {r}"));
        }
    }

    for (name, t) in [("box", &boxes), ("polygon", &polygons), ("disc", &discs)] {
        report(name, t);
    }
    for (name, t) in [("box", &boxes), ("polygon", &polygons), ("disc", &discs)] {
        assert_eq!(t.missed, 0, "{name}: missed contacts");
        assert_eq!(t.tangent_missed, 0, "{name}: missed tangent contacts");
        assert_eq!(t.false_positive, 0, "{name}: false positives");
        assert!(t.intersecting > t.pairs / 10 && t.separated > t.pairs / 10, "{name}: {t:?} is not a mixed sample");
    }
    assert!(boxes.pairs + polygons.pairs + discs.pairs >= 1_000_000);
}

/// A random scene of 1000 obstacles, a quarter of them with a time window.
fn random_scene(rng: &mut ChaCha8Rng) -> Vec<Obstacle> {
    (0..1000)
        .map(|_| {
            let m = [rng.gen_range(-50.0..50.0), rng.gen_range(-50.0..50.0)];
            let size = log_uniform(rng, 0.05, 1.5);
            let shape = match rng.gen_range(0..3) {
                0 => Shape::Box([m[0] - size, m[1] - 0.5 * size, m[0] + size, m[1] + 0.5 * size]),
                1 => Shape::Polygon(shifted(&random_polygon(rng, size), m)),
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

#[test]
fn the_obstacle_index_agrees_with_the_brute_force_loop() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let obstacles = random_scene(&mut rng);
    let index = ObstacleIndex::new(&obstacles);
    assert_eq!(index.len(), 1000);
    let (mut checks, mut brute_checks, mut contacts) = (0u64, 0u64, 0usize);
    for _ in 0..10_000 {
        let s = Sample::new(
            [rng.gen_range(-52.0..52.0), rng.gen_range(-52.0..52.0)],
            log_uniform(&mut rng, 0.05, 3.0),
            log_uniform(&mut rng, 0.01, 1.0) * 0.05,
            rng.gen_range(0.0..PI),
        );
        let t0 = rng.gen_range(-1.0..11.0);
        let window = [t0, t0 + rng.gen_range(0.0..0.5)];
        let present = |o: &Obstacle| o.time_window.is_none_or(|w| w[0] <= window[1] && window[0] <= w[1]);
        let brute: Vec<usize> = (0..obstacles.len())
            .filter(|&i| present(&obstacles[i]))
            .inspect(|_| brute_checks += 1)
            .filter(|&i| intersects_shape(&s.e, &obstacles[i].shape))
            .collect();
        let found = index.first_contact(&s.e, window, &mut checks);
        assert_eq!(
            found.is_some(),
            !brute.is_empty(),
            "{s:?} window {window:?}: index {found:?}, brute force {brute:?}"
        );
        if let Some(i) = found {
            assert!(brute.contains(&i), "{i} is not a contact");
            assert_eq!(index.obstacle(i), &obstacles[i]);
            contacts += 1;
        }
    }
    // The same kind of queries again, counting heap allocations: there must be none.
    let queries: Vec<(Sample, [f64; 2])> =
        (0..2000).map(|_| (Sample::random(&mut rng), [rng.gen_range(0.0..10.0), rng.gen_range(10.0..11.0)])).collect();
    let shapes: Vec<Shape> = obstacles.iter().take(300).map(|o| o.shape.clone()).collect();
    let (before, mut answers, mut more_checks) = (allocations(), 0usize, 0u64);
    for (s, window) in &queries {
        answers += usize::from(index.first_contact(&s.e, *window, &mut more_checks).is_some());
        for shape in &shapes {
            answers += usize::from(intersects_shape(&s.e, shape)) + usize::from(inside_shape(&s.e, shape));
        }
    }
    let allocated = allocations() - before;
    assert_eq!(allocated, 0, "{allocated} heap allocations in {} queries ({answers} answers)", queries.len());
    println!(
        "obstacle index: 10000 queries on 1000 obstacles, {contacts} with a contact; \
         {checks} narrow-phase tests against {brute_checks} for the brute-force loop"
    );
    assert!(contacts > 500 && contacts < 9500, "a mixed sample: {contacts} contacts");
    assert!(checks * 20 < brute_checks, "the broad phase prunes");
}

#[test]
fn grown_ellipses_contain_the_minkowski_sum() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..2000 {
        let s = Sample::random(&mut rng);
        let delta = log_uniform(&mut rng, 1e-4, 2.0);
        let g = s.e.grown(delta).expect("grown");
        let p = inverse_shape(&g);
        for _ in 0..64 {
            // A point of E ⊕ B(δ): a boundary point of E plus a vector of length δ.
            let (y, _) = s.boundary(rng.gen_range(0.0..TAU));
            let (sn, c) = rng.gen_range(0.0..TAU).sin_cos();
            let z = [y[0] + delta * c - g.center()[0], y[1] + delta * sn - g.center()[1]];
            let level = quad(&p, z, z);
            assert!(level <= 1.0 + 1e-9, "{s:?} δ {delta}: level {level}");
        }
        // And through the collision API: a disc of radius δ at distance δ from E reaches into
        // E ⊕ B(δ) ⊆ grown, and a box the grown ellipse is inside holds every sampled point.
        let (y, n) = s.boundary(rng.gen_range(0.0..TAU));
        let far = [y[0] + 2.0 * delta * n[0], y[1] + 2.0 * delta * n[1]];
        assert!(intersects_disc(&g, far, delta * (1.0 + 1e-6)), "{s:?} δ {delta}");
        let reach = (s.a + delta) * rng.gen_range(1.0..6.0);
        let b = [s.c[0] - reach, s.c[1] - reach, s.c[0] + reach, s.c[1] + reach];
        if inside_shape(&g, &Shape::Box(b)) {
            for _ in 0..64 {
                let (y, _) = s.boundary(rng.gen_range(0.0..TAU));
                let (sn, c) = rng.gen_range(0.0..TAU).sin_cos();
                let z = [y[0] + delta * c, y[1] + delta * sn];
                assert!(b[0] <= z[0] && z[0] <= b[2] && b[1] <= z[1] && z[1] <= b[3], "{s:?} δ {delta}");
            }
        }
    }
}
