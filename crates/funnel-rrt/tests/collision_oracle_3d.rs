//! The 3D collision layer against independent oracles, on random and on constructed tangent pairs.
//!
//! The oracles share no code with the library's whitening map, root finder or GJK. Each ellipsoid
//! is generated from its centre `c`, semi-axes `aₖ` and a random rotation (rows `uₖ`), and the
//! oracle builds `Σ = Σₖ aₖ² uₖuₖᵀ` and `P = Σ⁻¹ = Σₖ uₖuₖᵀ / aₖ²` from those, not from the
//! library's Cholesky factor. For every pair it computes, by a method of its own per shape, the
//! minimiser `y*` of the level `q(y) = (y − c)ᵀ P (y − c)` over the shape:
//!
//! - box: all 27 faces of the box (each coordinate free, at its lower or at its upper bound), the
//!   level minimised on each face's affine hull by Cramer's rule on the block of `P`, kept when
//!   the minimiser lies in the face (the library measures at most three faces, in whitened
//!   coordinates);
//! - sphere `B(p, r)`: the Lagrange condition `y − p = (P + μI)⁻¹ P (c − p)` with `|y − p| = r`,
//!   solved for `μ` by bisection in the generating eigenbasis (the library solves the
//!   point–ellipsoid distance by Newton);
//! - vertical cylinder: the shadow of `E` on the `x`–`y` plane (the marginal `Σ_xy`) against the
//!   disc by the same bisection in 2D, lifted to the best height; if that height is outside
//!   `[z₀, z₁]`, the minimum lies on the nearer cap (by convexity), where the level is a 2D
//!   quadratic minimised over the disc again;
//! - convex hull: the centre inside some tetrahedron of the points (Carathéodory), or else the
//!   level minimised over every triangle of the points (interior by Cramer, edges clamped): the
//!   boundary of the hull is covered by triangles of its vertices, and every triangle lies in it.
//!
//! `y*` is a point of the shape, so `q(y*) ≤ 1 − 4e-9` *proves* a contact. For a separation the
//! oracle needs a proof too: the direction `g = P (y* − c)` gives
//! `lb = min_{y ∈ S} g·(y − c) / √(gᵀΣg)`, a lower bound of the whitened distance `√(min q)` for
//! any `g` (equal to it at the true minimiser), and `(min_{y ∈ S} g·(y − c) − √(gᵀΣg)) / |g|` a
//! lower bound of the Euclidean gap. A pair is *surely separated* when `lb ≥ 1 + M_w` and the gap
//! is at least `M_p` times the pair's scale (shape size + major semi-axis + distance of the
//! centres): `M_w = 5e-9` for the closed forms (box: the level is decided at `1 + 1e-9`; sphere),
//! `1e-6` for the GJK-based tests (cylinder, hull: GJK may stop at a relative `√(10 ε) ≈ 4.7e-8`, which
//! their documentation allows as conservatism), `M_p = 5e-9` (the sphere's slack is Euclidean,
//! `1e-9` of the scale). Everything between is "undecided" and not scored; missed contacts and
//! false positives must both be zero, and at most 5 % of the pairs may be undecided.
//!
//! The pairs: 150 000 random ones per kind (ellipsoids with axis ratios up to 1e2 and random
//! rotations; obstacles of sizes 0.02–2 near them or anywhere), and 15 000 constructed tangent
//! configurations per kind (a box's corner or face, a sphere, a cylinder's rim, side or cap, a
//! hull's vertex or facet touching the ellipsoid from outside), each reported as a contact as
//! built, then scored pushed in and pulled out along the normal by three margins.
//!
//! A third channel needs no optimisation at all: points sampled inside `E`, tested with
//! `Shape3::contains`, prove contacts directly; the library must report each, and the oracle must
//! not have called such a pair separated.

use funnel_rrt::collision::{
    inside_box3, inside_cylinder, inside_shape3, inside_sphere, intersects_box3, intersects_convex,
    intersects_cylinder, intersects_shape3, intersects_sphere, Ellipsoid, ObstacleIndex3,
};
use funnel_rrt::{Obstacle3, Shape3};
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::TAU;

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

/// Random pairs per shape kind (four kinds).
const PAIRS_PER_SHAPE: usize = 150_000;
/// Constructed tangent configurations per shape kind (each also pushed in and pulled out).
const TANGENT_PER_SHAPE: usize = 15_000;
/// Points sampled inside the ellipsoid per pair (the sampling channel).
const INSIDE_SAMPLES: usize = 12;
/// A contact is proved when the level at a point of the shape is at most this.
const CONTACT_LEVEL: f64 = 1.0 - 4e-9;
/// The relative Euclidean margin of a sure separation.
const GAP_MARGIN: f64 = 5e-9;

type V = [f64; 3];
type M = [[f64; 3]; 3];

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn norm(a: V) -> f64 {
    dot(a, a).sqrt()
}
fn mul(m: &M, v: V) -> V {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// An ellipsoid with its generating parameters (the oracle's ground truth).
#[derive(Clone, Copy, Debug)]
struct Sample {
    c: V,
    a: V,
    /// Rows: the unit axis directions.
    u: M,
    /// `Σ` and `P = Σ⁻¹` from the parameters.
    sigma: M,
    p: M,
    e: Ellipsoid,
}

impl Sample {
    fn new(c: V, a: V, u: M) -> Self {
        let mut sigma = [[0.0; 3]; 3];
        let mut p = [[0.0; 3]; 3];
        for k in 0..3 {
            for i in 0..3 {
                for j in 0..3 {
                    sigma[i][j] += a[k] * a[k] * u[k][i] * u[k][j];
                    p[i][j] += u[k][i] * u[k][j] / (a[k] * a[k]);
                }
            }
        }
        let e = Ellipsoid::from_axes(c, a, u).expect("a valid ellipsoid");
        Self { c, a, u, sigma, p, e }
    }

    /// Centre in `[−5, 5]³`, major semi-axis in `[0.05, 2]`, axis ratios up to 1e2 in all, a
    /// uniformly random rotation.
    fn random(rng: &mut ChaCha8Rng) -> Self {
        let c = [0, 1, 2].map(|_| rng.gen_range(-5.0..5.0));
        let a0 = log_uniform(rng, 0.05, 2.0);
        let total = log_uniform(rng, 1.0, 1e2);
        let a1 = a0 / total.powf(rng.gen_range(0.0..1.0));
        Self::new(c, [a0, a1, a0 / total], random_rotation(rng))
    }

    fn level(&self, y: V) -> f64 {
        let d = sub(y, self.c);
        dot(d, mul(&self.p, d))
    }

    /// `√(gᵀΣg)`: the half-width of `E` along `g`.
    fn spread(&self, g: V) -> f64 {
        dot(g, mul(&self.sigma, g)).max(0.0).sqrt()
    }

    /// The boundary point in the direction `v` (unit) of the generating frame, and the outward
    /// unit normal there.
    fn boundary(&self, v: V) -> (V, V) {
        let mut y = self.c;
        let mut n = [0.0; 3];
        for (k, vk) in v.iter().enumerate() {
            y = add(y, scale(self.u[k], self.a[k] * vk));
            n = add(n, scale(self.u[k], vk / self.a[k]));
        }
        (y, scale(n, 1.0 / norm(n)))
    }

    /// A point uniformly inside `E`.
    fn inside(&self, rng: &mut ChaCha8Rng) -> V {
        let v = random_unit(rng);
        let rho = rng.gen_range(0.0f64..1.0).cbrt();
        let mut y = self.c;
        for (k, vk) in v.iter().enumerate() {
            y = add(y, scale(self.u[k], self.a[k] * rho * vk));
        }
        y
    }
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.gen_range(lo.ln()..hi.ln()).exp()
}

fn random_unit(rng: &mut ChaCha8Rng) -> V {
    loop {
        let v = [0, 1, 2].map(|_| rng.gen_range(-1.0..1.0));
        let n = norm(v);
        if n > 1e-3 && n <= 1.0 {
            return scale(v, 1.0 / n);
        }
    }
}

/// A uniformly random rotation (a random unit quaternion), as orthonormal rows.
fn random_rotation(rng: &mut ChaCha8Rng) -> M {
    let q = loop {
        let q = [0, 1, 2, 3].map(|_| rng.gen_range(-1.0..1.0f64));
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 1e-3 && n <= 1.0 {
            break q.map(|x| x / n);
        }
    };
    let [w, x, y, z] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// The oracle's verdict on one pair.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Verdict {
    Intersecting,
    Separated,
    Undecided,
}

/// What the oracle found: the minimiser `y*` (a point of the shape), its level, and the lower
/// bounds of the direction `g = P (y* − c)`.
#[derive(Clone, Copy, Debug)]
struct Finding {
    /// The minimiser found (printed with a failure).
    #[allow(dead_code)]
    witness: V,
    level: f64,
    /// Lower bound of the whitened distance.
    lb: f64,
    /// Lower bound of the Euclidean gap.
    gap: f64,
}

/// The oracle's shape: `Shape3` plus what each method needs.
trait OracleShape {
    /// The minimiser of the level over the shape (a point of the shape).
    fn minimiser(&self, s: &Sample) -> V;
    /// `min_{y ∈ S} g·y`.
    fn min_linear(&self, g: V) -> f64;
    /// The size used in the Euclidean margin.
    fn size(&self) -> f64;
    fn centre(&self) -> V;
}

fn find(s: &Sample, shape: &dyn OracleShape) -> Finding {
    let witness = shape.minimiser(s);
    let level = s.level(witness);
    let g = mul(&s.p, sub(witness, s.c));
    let (low, spread) = (shape.min_linear(g) - dot(g, s.c), s.spread(g));
    let (lb, gap) = if norm(g) > 0.0 { (low / spread, (low - spread) / norm(g)) } else { (0.0, f64::NEG_INFINITY) };
    Finding { witness, level, lb, gap }
}

fn verdict(s: &Sample, shape: &dyn OracleShape, f: &Finding, whitened_margin: f64) -> Verdict {
    let scale = shape.size() + s.a[0] + norm(sub(shape.centre(), s.c));
    if f.level <= CONTACT_LEVEL {
        Verdict::Intersecting
    } else if f.lb >= 1.0 + whitened_margin && f.gap >= GAP_MARGIN * scale {
        Verdict::Separated
    } else {
        Verdict::Undecided
    }
}

/// Solves the symmetric positive definite system `A x = b` of size 1–3 by Cramer's rule.
fn solve(a: &[[f64; 3]; 3], b: V, n: usize) -> Option<V> {
    match n {
        1 => (a[0][0] > 0.0).then(|| [b[0] / a[0][0], 0.0, 0.0]),
        2 => {
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            (det > 0.0).then(|| [(b[0] * a[1][1] - a[0][1] * b[1]) / det, (a[0][0] * b[1] - b[0] * a[1][0]) / det, 0.0])
        }
        _ => {
            let det3 = |m: &M| {
                m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
            };
            let det = det3(a);
            if det.is_nan() || det <= 0.0 {
                return None;
            }
            let mut x = [0.0; 3];
            for (k, xk) in x.iter_mut().enumerate() {
                let mut m = *a;
                for i in 0..3 {
                    m[i][k] = b[i];
                }
                *xk = det3(&m) / det;
            }
            Some(x)
        }
    }
}

struct OBox([f64; 6]);

impl OracleShape for OBox {
    fn minimiser(&self, s: &Sample) -> V {
        let b = self.0;
        let mut best = (f64::INFINITY, s.c);
        // Pattern digit k: 0 free, 1 at the lower bound, 2 at the upper bound.
        for pattern in 0..27usize {
            let state = [pattern % 3, (pattern / 3) % 3, pattern / 9];
            let free: Vec<usize> = (0..3).filter(|&i| state[i] == 0).collect();
            let mut d = [0.0; 3];
            for i in 0..3 {
                d[i] = match state[i] {
                    1 => b[i] - s.c[i],
                    2 => b[i + 3] - s.c[i],
                    _ => 0.0,
                };
            }
            if !free.is_empty() {
                // Minimise over the free offsets: P_ff x = −P_fF d_F.
                let mut a = [[0.0; 3]; 3];
                let mut rhs = [0.0; 3];
                for (r, &i) in free.iter().enumerate() {
                    for (col, &j) in free.iter().enumerate() {
                        a[r][col] = s.p[i][j];
                    }
                    rhs[r] = -(0..3).filter(|j| state[*j] != 0).map(|j| s.p[i][j] * d[j]).sum::<f64>();
                }
                let Some(x) = solve(&a, rhs, free.len()) else { continue };
                for (r, &i) in free.iter().enumerate() {
                    d[i] = x[r];
                }
            }
            // The fixed coordinates exactly on the bounds (c + (b − c) need not round to b).
            let y: V = [0, 1, 2].map(|i| match state[i] {
                1 => b[i],
                2 => b[i + 3],
                _ => s.c[i] + d[i],
            });
            if (0..3).all(|i| b[i] <= y[i] && y[i] <= b[i + 3]) {
                let level = s.level(y);
                if level < best.0 {
                    best = (level, y);
                }
            }
        }
        best.1
    }

    fn min_linear(&self, g: V) -> f64 {
        (0..3).map(|i| (g[i] * self.0[i]).min(g[i] * self.0[i + 3])).sum()
    }

    fn size(&self) -> f64 {
        norm(sub([self.0[3], self.0[4], self.0[5]], [self.0[0], self.0[1], self.0[2]]))
    }

    fn centre(&self) -> V {
        [0, 1, 2].map(|i| 0.5 * (self.0[i] + self.0[i + 3]))
    }
}

/// `min_{|x − p| ≤ r} (x − c)ᵀ Q (x − c)` in dimension `n` (2 or 3) for `Q = Σₖ λₖ vₖvₖᵀ`
/// (orthonormal `vₖ`): the minimiser `x = p + Σₖ λₖ/(λₖ + μ) wₖ vₖ`, `w = V(c − p)`, with `μ ≥ 0`
/// found by bisection on `|x − p| = r` (decreasing in `μ`); `x = c` if `|c − p| ≤ r`.
fn ball_qp(lambda: &[f64], v: &[V], c: V, p: V, r: f64) -> V {
    let d = sub(c, p);
    if norm(d) <= r {
        return c;
    }
    let w: Vec<f64> = v.iter().map(|vk| dot(*vk, d)).collect();
    let at = |mu: f64| {
        let mut x = [0.0; 3];
        for k in 0..lambda.len() {
            x = add(x, scale(v[k], lambda[k] / (lambda[k] + mu) * w[k]));
        }
        x
    };
    let lmax = lambda.iter().cloned().fold(0.0, f64::max);
    let (mut lo, mut hi) = (0.0, lmax * norm(d) / r.max(1e-300) + 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if norm(at(mid)) > r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // `hi` keeps |x − p| ≤ r; shrink onto the ball against rounding.
    let x = at(hi);
    let len = norm(x);
    add(p, if len > r { scale(x, r / len) } else { x })
}

struct OSphere {
    center: V,
    radius: f64,
}

impl OracleShape for OSphere {
    fn minimiser(&self, s: &Sample) -> V {
        let lambda: Vec<f64> = s.a.iter().map(|a| 1.0 / (a * a)).collect();
        ball_qp(&lambda, &s.u, s.c, self.center, self.radius)
    }
    fn min_linear(&self, g: V) -> f64 {
        dot(g, self.center) - self.radius * norm(g)
    }
    fn size(&self) -> f64 {
        2.0 * self.radius
    }
    fn centre(&self) -> V {
        self.center
    }
}

struct OCylinder {
    center: [f64; 2],
    radius: f64,
    z: [f64; 2],
}

/// The eigen-decomposition of a symmetric positive definite 2×2 matrix, as vectors in the
/// `x`–`y` plane of ℝ³.
fn eigen2(m: [[f64; 2]; 2]) -> ([f64; 2], [V; 2]) {
    let (a, b, d) = (m[0][0], m[0][1], m[1][1]);
    let half = 0.5 * (a - d);
    let h = half.hypot(b);
    let l1 = 0.5 * (a + d) + h;
    let l2 = (a * d - b * b) / l1;
    let t = 0.5 * b.atan2(half);
    let (sn, cs) = t.sin_cos();
    ([l1, l2], [[cs, sn, 0.0], [-sn, cs, 0.0]])
}

impl OracleShape for OCylinder {
    fn minimiser(&self, s: &Sample) -> V {
        let (c, sg) = (s.c, &s.sigma);
        let p2 = [self.center[0], self.center[1], 0.0];
        let flat = |x: V| [x[0], x[1], 0.0];
        // The shadow: min over the disc of (x − c)ᵀ Σ_xy⁻¹ (x − c).
        let det = sg[0][0] * sg[1][1] - sg[0][1] * sg[1][0];
        let q_xy = [[sg[1][1] / det, -sg[0][1] / det], [-sg[1][0] / det, sg[0][0] / det]];
        let (lambda, v) = eigen2(q_xy);
        let x = ball_qp(&lambda, &v, flat(c), p2, self.radius);
        // The best height over x: c_z + Σ_z,xy Σ_xy⁻¹ (x − c_xy).
        let dx = [x[0] - c[0], x[1] - c[1]];
        let k = [q_xy[0][0] * dx[0] + q_xy[0][1] * dx[1], q_xy[1][0] * dx[0] + q_xy[1][1] * dx[1]];
        let z = c[2] + sg[2][0] * k[0] + sg[2][1] * k[1];
        if self.z[0] <= z && z <= self.z[1] {
            return [x[0], x[1], z];
        }
        // The nearer cap: (x − x₀)ᵀ P_xx (x − x₀) + const, x₀ = c_xy − P_xx⁻¹ P_xz (z_cap − c_z).
        let zc = if z > self.z[1] { self.z[1] } else { self.z[0] };
        let pm = &s.p;
        let pxx = [[pm[0][0], pm[0][1]], [pm[1][0], pm[1][1]]];
        let detp = pxx[0][0] * pxx[1][1] - pxx[0][1] * pxx[1][0];
        let rhs = [pm[0][2] * (zc - c[2]), pm[1][2] * (zc - c[2])];
        let shift =
            [(pxx[1][1] * rhs[0] - pxx[0][1] * rhs[1]) / detp, (pxx[0][0] * rhs[1] - pxx[1][0] * rhs[0]) / detp];
        let x0 = [c[0] - shift[0], c[1] - shift[1], 0.0];
        let (lambda, v) = eigen2(pxx);
        let x = ball_qp(&lambda, &v, x0, p2, self.radius);
        [x[0], x[1], zc]
    }
    fn min_linear(&self, g: V) -> f64 {
        g[0] * self.center[0] + g[1] * self.center[1] - self.radius * g[0].hypot(g[1])
            + (g[2] * self.z[0]).min(g[2] * self.z[1])
    }
    fn size(&self) -> f64 {
        (2.0 * self.radius).hypot(self.z[1] - self.z[0])
    }
    fn centre(&self) -> V {
        [self.center[0], self.center[1], 0.5 * (self.z[0] + self.z[1])]
    }
}

struct OHull(Vec<V>);

/// The signed volume of the tetrahedron (times 6).
fn volume(a: V, b: V, c: V, d: V) -> f64 {
    dot(sub(b, a), cross(sub(c, a), sub(d, a)))
}

fn in_tetrahedron(p: V, t: [V; 4]) -> bool {
    let total = volume(t[0], t[1], t[2], t[3]);
    if total == 0.0 {
        return false;
    }
    [volume(p, t[1], t[2], t[3]), volume(t[0], p, t[2], t[3]), volume(t[0], t[1], p, t[3]), volume(t[0], t[1], t[2], p)]
        .iter()
        .all(|v| v * total >= 0.0)
}

/// The minimiser of the level on the segment `[a, a + f]`.
fn segment_min(s: &Sample, a: V, f: V) -> V {
    let pf = mul(&s.p, f);
    let denom = dot(f, pf);
    let t = if denom > 0.0 { (-dot(sub(a, s.c), pf) / denom).clamp(0.0, 1.0) } else { 0.0 };
    add(a, scale(f, t))
}

impl OHull {
    fn contains_centre(&self, c: V) -> bool {
        let n = self.0.len();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    for l in k + 1..n {
                        if in_tetrahedron(c, [self.0[i], self.0[j], self.0[k], self.0[l]]) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

impl OracleShape for OHull {
    fn minimiser(&self, s: &Sample) -> V {
        if self.contains_centre(s.c) {
            return s.c;
        }
        let pts = &self.0;
        let n = pts.len();
        let mut best = (f64::INFINITY, pts[0]);
        let mut consider = |y: V| {
            let level = s.level(y);
            if level < best.0 {
                best = (level, y);
            }
        };
        for i in 0..n {
            for j in i + 1..n {
                consider(segment_min(s, pts[i], sub(pts[j], pts[i])));
                for k in j + 1..n {
                    // y = pᵢ + σ e₁ + τ e₂, σ, τ ≥ 0, σ + τ ≤ 1.
                    let (e1, e2) = (sub(pts[j], pts[i]), sub(pts[k], pts[i]));
                    let d0 = sub(pts[i], s.c);
                    let (pe1, pe2) = (mul(&s.p, e1), mul(&s.p, e2));
                    let a = [[dot(e1, pe1), dot(e1, pe2), 0.0], [dot(e2, pe1), dot(e2, pe2), 0.0], [0.0; 3]];
                    if let Some(x) = solve(&a, [-dot(d0, pe1), -dot(d0, pe2), 0.0], 2) {
                        if x[0] >= 0.0 && x[1] >= 0.0 && x[0] + x[1] <= 1.0 {
                            consider(add(pts[i], add(scale(e1, x[0]), scale(e2, x[1]))));
                        }
                    }
                }
            }
        }
        best.1
    }
    fn min_linear(&self, g: V) -> f64 {
        self.0.iter().map(|p| dot(g, *p)).fold(f64::INFINITY, f64::min)
    }
    fn size(&self) -> f64 {
        let c = self.centre();
        2.0 * self.0.iter().map(|p| norm(sub(*p, c))).fold(0.0, f64::max)
    }
    fn centre(&self) -> V {
        let n = self.0.len() as f64;
        [0, 1, 2].map(|i| self.0.iter().map(|p| p[i]).sum::<f64>() / n)
    }
}

/// Per-kind tallies.
#[derive(Default, Debug)]
struct Tally {
    pairs: usize,
    intersecting: usize,
    separated: usize,
    undecided: usize,
    missed: usize,
    false_positive: usize,
    sampled_contacts: usize,
    sampled_missed: usize,
    tangent: usize,
    tangent_missed: usize,
    /// The largest whitened lower bound `lb − 1` among pairs the library called a contact.
    widest_reported_gap: f64,
}

impl Tally {
    fn score(&mut self, verdict: Verdict, f: &Finding, answer: bool, what: &dyn Fn() -> String) {
        self.pairs += 1;
        if answer && f.level > 1.0 {
            self.widest_reported_gap = self.widest_reported_gap.max(f.lb - 1.0);
        }
        match verdict {
            Verdict::Intersecting => {
                self.intersecting += 1;
                if !answer {
                    self.missed += 1;
                    if self.missed <= 5 {
                        eprintln!("MISSED contact: {} ({f:?})", what());
                    }
                }
            }
            Verdict::Separated => {
                self.separated += 1;
                if answer {
                    self.false_positive += 1;
                    if self.false_positive <= 5 {
                        eprintln!("FALSE positive: {} ({f:?})", what());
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

/// Points sampled inside the ellipsoid that the shape contains prove a contact: the library must
/// report it, and the oracle must not have found the pair separated.
fn sample_channel(rng: &mut ChaCha8Rng, s: &Sample, shape: &Shape3, verdict: Verdict, answer: bool, t: &mut Tally) {
    if (0..INSIDE_SAMPLES).any(|_| shape.contains(s.inside(rng))) {
        t.sampled_contacts += 1;
        assert_ne!(verdict, Verdict::Separated, "the oracle calls a sampled contact separated: {s:?} {shape:?}");
        if !answer {
            t.sampled_missed += 1;
            eprintln!("MISSED sampled contact: {s:?} {shape:?}");
        }
    }
}

/// A point near the ellipsoid, or anywhere in the scene: where a random obstacle is centred.
fn obstacle_centre(rng: &mut ChaCha8Rng, s: &Sample, size: f64) -> V {
    if rng.gen_bool(0.2) {
        return [0, 1, 2].map(|_| rng.gen_range(-8.0..8.0));
    }
    let dist = rng.gen_range(0.0..1.3) * (s.a[0] + size);
    add(s.c, scale(random_unit(rng), dist))
}

/// A random convex point set about the origin of size about `size`: points on an anisotropic
/// ellipsoid, or uniform in a box (4 to 12 points, not flat).
fn random_hull(rng: &mut ChaCha8Rng, size: f64) -> Vec<V> {
    loop {
        let n = rng.gen_range(4..=12);
        let pts: Vec<V> = if rng.gen_bool(0.5) {
            let axes = [size, size * log_uniform(rng, 0.1, 1.0), size * log_uniform(rng, 0.1, 1.0)];
            let r = random_rotation(rng);
            (0..n)
                .map(|_| {
                    let v = random_unit(rng);
                    (0..3).fold([0.0; 3], |y, k| add(y, scale(r[k], axes[k] * v[k])))
                })
                .collect()
        } else {
            (0..n).map(|_| [0, 1, 2].map(|_| rng.gen_range(-size..size))).collect()
        };
        let solid = (0..n).any(|i| {
            (i + 1..n).any(|j| {
                (j + 1..n)
                    .any(|k| (k + 1..n).any(|l| volume(pts[i], pts[j], pts[k], pts[l]).abs() > 1e-3 * size.powi(3)))
            })
        });
        if solid {
            return pts;
        }
    }
}

fn shifted(pts: &[V], d: V) -> Vec<V> {
    pts.iter().map(|p| add(*p, d)).collect()
}

/// The rotation taking the unit vector `from` onto the unit vector `to` (Rodrigues), as rows.
fn rotation_between(from: V, to: V) -> M {
    let v = cross(from, to);
    let c = dot(from, to);
    if c < -1.0 + 1e-12 {
        // Opposite: a half turn about any axis perpendicular to `from`.
        let axis = if from[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let k = cross(from, axis);
        let k = scale(k, 1.0 / norm(k));
        return [0, 1, 2].map(|i| [0, 1, 2].map(|j| 2.0 * k[i] * k[j] - if i == j { 1.0 } else { 0.0 }));
    }
    let vx = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let f = 1.0 / (1.0 + c);
    [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            let vx2: f64 = (0..3).map(|k| vx[i][k] * vx[k][j]).sum();
            (if i == j { 1.0 } else { 0.0 }) + vx[i][j] + f * vx2
        })
    })
}

/// The facets of the hull of `pts` as `(outward unit normal, a point on it)`: the planes through
/// three points with every point on one side (the oracle's own, for the tangent constructions).
fn facets(pts: &[V]) -> Vec<(V, V)> {
    let n = pts.len();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let nrm = cross(sub(pts[j], pts[i]), sub(pts[k], pts[i]));
                let len = norm(nrm);
                if len < 1e-9 {
                    continue;
                }
                let nrm = scale(nrm, 1.0 / len);
                let sides: Vec<f64> = pts.iter().map(|p| dot(nrm, sub(*p, pts[i]))).collect();
                if sides.iter().all(|s| *s <= 1e-12) {
                    out.push((nrm, scale(add(add(pts[i], pts[j]), pts[k]), 1.0 / 3.0)));
                } else if sides.iter().all(|s| *s >= -1e-12) {
                    out.push((scale(nrm, -1.0), scale(add(add(pts[i], pts[j]), pts[k]), 1.0 / 3.0)));
                }
            }
        }
    }
    out
}

fn report(name: &str, t: &Tally) {
    println!(
        "{name:>8}: {} pairs ({} surely intersecting, {} surely separated, {} undecided): {} missed contacts, \
         {} false positives; {} contacts proved by sampling, {} missed; {} tangent configurations, {} missed; \
         widest whitened gap reported as a contact: {:.2e}",
        t.pairs,
        t.intersecting,
        t.separated,
        t.undecided,
        t.missed,
        t.false_positive,
        t.sampled_contacts,
        t.sampled_missed,
        t.tangent,
        t.tangent_missed,
        t.widest_reported_gap,
    );
}

/// The whitened margins of a sure separation.
const CLOSED_FORM_MARGIN: f64 = 5e-9;
const GJK_MARGIN: f64 = 1e-6;

#[test]
fn random_and_tangent_pairs_against_the_oracles() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x3d_c011_1de5);
    let mut tallies: [Tally; 4] = Default::default();
    let names = ["box", "sphere", "cylinder", "hull"];
    let margins = [CLOSED_FORM_MARGIN, CLOSED_FORM_MARGIN, GJK_MARGIN, GJK_MARGIN];

    // Scores one pair in all three channels.
    let score = |rng: &mut ChaCha8Rng, kind: usize, s: &Sample, shape: &Shape3, t: &mut [Tally; 4]| {
        let oracle: Box<dyn OracleShape> = oracle_of(shape);
        let f = find(s, oracle.as_ref());
        // Weak duality: the lower bound never exceeds the distance at a point of the shape.
        assert!(f.lb <= f.level.sqrt() * (1.0 + 1e-9) + 1e-12, "oracle bounds cross: {f:?} {s:?} {shape:?}");
        let v = verdict(s, oracle.as_ref(), &f, margins[kind]);
        let answer = intersects_shape3(&s.e, shape);
        t[kind].score(v, &f, answer, &|| format!("{s:?} {shape:?}"));
        sample_channel(rng, s, shape, v, answer, &mut t[kind]);
    };

    for _ in 0..PAIRS_PER_SHAPE {
        let s = Sample::random(&mut rng);
        let h = [0, 1, 2].map(|_| log_uniform(&mut rng, 0.02, 2.0));
        let m = obstacle_centre(&mut rng, &s, h[0].max(h[1]).max(h[2]));
        let b = Shape3::Box([m[0] - h[0], m[1] - h[1], m[2] - h[2], m[0] + h[0], m[1] + h[1], m[2] + h[2]]);
        score(&mut rng, 0, &s, &b, &mut tallies);

        let s = Sample::random(&mut rng);
        let r = log_uniform(&mut rng, 0.02, 2.0);
        let center = obstacle_centre(&mut rng, &s, r);
        score(&mut rng, 1, &s, &Shape3::Sphere { center, radius: r }, &mut tallies);

        let s = Sample::random(&mut rng);
        let (r, half) = (log_uniform(&mut rng, 0.02, 2.0), log_uniform(&mut rng, 0.02, 2.0));
        let m = obstacle_centre(&mut rng, &s, r.max(half));
        let cyl = Shape3::Cylinder { center: [m[0], m[1]], radius: r, z: [m[2] - half, m[2] + half] };
        score(&mut rng, 2, &s, &cyl, &mut tallies);

        let s = Sample::random(&mut rng);
        let size = log_uniform(&mut rng, 0.02, 2.0);
        let m = obstacle_centre(&mut rng, &s, size);
        let hull = Shape3::Convex(shifted(&random_hull(&mut rng, size), m));
        score(&mut rng, 3, &s, &hull, &mut tallies);
    }

    // Constructed tangent configurations: exactly tangent (must be reported: the slack is far
    // above the rounding of the construction), then pushed in and pulled out along the normal by
    // three times the whitened margin of the kind (so that the oracle can decide them).
    for _ in 0..TANGENT_PER_SHAPE {
        for kind in 0..4 {
            let s = Sample::random(&mut rng);
            let (y, n) = s.boundary(random_unit(&mut rng));
            let size = log_uniform(&mut rng, 0.02, 2.0);
            // Each construction gives the shape and the outward normal of E where they touch.
            let (shape, normal) = match kind {
                0 => tangent_box(&mut rng, &s, y, n, size),
                1 => (Shape3::Sphere { center: add(y, scale(n, size)), radius: size }, n),
                2 => tangent_cylinder(&mut rng, &s, y, n, size),
                _ => (tangent_hull(&mut rng, y, n, size), n),
            };
            tallies[kind].tangent(intersects_shape3(&s.e, &shape), &|| format!("{s:?} {shape:?}"));
            // Moving the shape by `step` along the normal changes the whitened distance by at
            // least 3 whitened margins (the support of E along the normal is √(nᵀΣn)) and the
            // Euclidean gap by at least 3 Euclidean margins, so that the oracle can decide.
            let o = oracle_of(&shape);
            let pair_scale = o.size() + s.a[0] + norm(sub(o.centre(), s.c));
            let step = 3.0 * (margins[kind] * s.spread(normal)).max(GAP_MARGIN * pair_scale);
            for sign in [-1.0, 1.0] {
                let moved = translated(&shape, scale(normal, sign * step));
                score(&mut rng, kind, &s, &moved, &mut tallies);
            }
        }
    }

    for (name, t) in names.iter().zip(&tallies) {
        report(name, t);
    }
    for (name, t) in names.iter().zip(&tallies) {
        assert_eq!(t.missed, 0, "{name}: missed contacts");
        assert_eq!(t.sampled_missed, 0, "{name}: missed sampled contacts");
        assert_eq!(t.tangent_missed, 0, "{name}: missed tangent contacts");
        assert_eq!(t.false_positive, 0, "{name}: false positives");
        assert!(t.intersecting > t.pairs / 10 && t.separated > t.pairs / 10, "{name}: {t:?} is not a mixed sample");
        assert!(t.undecided * 20 < t.pairs, "{name}: {t:?}: the oracle decides too little");
    }
}

/// A box touching `E` at `y` from outside: with a corner at `y` and lying in the outer
/// half-space of `n`; or, every other time, touching E's AABB at its extreme point along a random
/// axis `eᵢ` (then the normal there is `eᵢ`).
fn tangent_box(rng: &mut ChaCha8Rng, s: &Sample, y: V, n: V, size: f64) -> (Shape3, V) {
    if rng.gen_bool(0.5) {
        let w = [0, 1, 2].map(|_| log_uniform(rng, 0.02, 2.0));
        let mut b = [0.0; 6];
        for i in 0..3 {
            (b[i], b[i + 3]) = if n[i] >= 0.0 { (y[i], y[i] + w[i]) } else { (y[i] - w[i], y[i]) };
        }
        return (Shape3::Box(b), n);
    }
    let i = rng.gen_range(0..3);
    let half = s.e.half_widths();
    let mut b = [0, 1, 2, 0, 1, 2].map(|k| s.c[k]);
    for k in 0..3 {
        b[k] -= half[k] + size;
        b[k + 3] += half[k] + size;
    }
    (b[i], b[i + 3]) = (s.c[i] + half[i], s.c[i] + half[i] + size);
    let mut e = [0.0; 3];
    e[i] = 1.0;
    (Shape3::Box(b), e)
}

fn translated(shape: &Shape3, d: V) -> Shape3 {
    match shape {
        Shape3::Box(b) => Shape3::Box([b[0] + d[0], b[1] + d[1], b[2] + d[2], b[3] + d[0], b[4] + d[1], b[5] + d[2]]),
        Shape3::Sphere { center, radius } => Shape3::Sphere { center: add(*center, d), radius: *radius },
        Shape3::Cylinder { center, radius, z } => Shape3::Cylinder {
            center: [center[0] + d[0], center[1] + d[1]],
            radius: *radius,
            z: [z[0] + d[2], z[1] + d[2]],
        },
        Shape3::Convex(p) => Shape3::Convex(shifted(p, d)),
    }
}

/// A cylinder touching `E` from outside, with the normal of `E` there: at its rim (the
/// cylinder's support point in `−n` put at `y`), along its side at the point of `E` with a
/// horizontal normal, or on a cap at the point with a vertical normal (a third of the time each).
fn tangent_cylinder(rng: &mut ChaCha8Rng, s: &Sample, y: V, n: V, size: f64) -> (Shape3, V) {
    let height = log_uniform(rng, 0.02, 2.0);
    match rng.gen_range(0..3) {
        0 => {
            let len = n[0].hypot(n[1]);
            let center = [y[0] + size * n[0] / len, y[1] + size * n[1] / len];
            let z = if n[2] > 0.0 { [y[2], y[2] + height] } else { [y[2] - height, y[2]] };
            (Shape3::Cylinder { center, radius: size, z }, n)
        }
        1 => {
            // The point of E with outward normal h (horizontal): c + Σh / √(hᵀΣh).
            let t = rng.gen_range(0.0..TAU);
            let h = [t.cos(), t.sin(), 0.0];
            let yh = add(s.c, scale(mul(&s.sigma, h), 1.0 / s.spread(h)));
            let f = rng.gen_range(0.05..0.95);
            let cylinder = Shape3::Cylinder {
                center: [yh[0] + size * h[0], yh[1] + size * h[1]],
                radius: size,
                z: [yh[2] - f * height, yh[2] + (1.0 - f) * height],
            };
            (cylinder, h)
        }
        _ => {
            let up = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            let h = [0.0, 0.0, up];
            let yh = add(s.c, scale(mul(&s.sigma, h), 1.0 / s.spread(h)));
            let off = scale(random_unit(rng), 0.9 * size);
            let z = if up > 0.0 { [yh[2], yh[2] + height] } else { [yh[2] - height, yh[2]] };
            (Shape3::Cylinder { center: [yh[0] + off[0], yh[1] + off[1]], radius: size, z }, h)
        }
    }
}

/// A hull touching `E` at `y` from outside: at its support vertex in `−n`, or, every other time,
/// with a facet rotated onto the tangent plane and its centroid put at `y`.
fn tangent_hull(rng: &mut ChaCha8Rng, y: V, n: V, size: f64) -> Shape3 {
    let pts = random_hull(rng, size);
    if rng.gen_bool(0.5) {
        let v = pts
            .iter()
            .copied()
            .fold((f64::INFINITY, pts[0]), |best, p| if dot(n, p) < best.0 { (dot(n, p), p) } else { best })
            .1;
        return Shape3::Convex(shifted(&pts, sub(y, v)));
    }
    let fs = facets(&pts);
    let (normal, anchor) = fs[rng.gen_range(0..fs.len())];
    let r = rotation_between(normal, scale(n, -1.0));
    Shape3::Convex(pts.iter().map(|p| add(y, mul(&r, sub(*p, anchor)))).collect())
}

fn oracle_of(shape: &Shape3) -> Box<dyn OracleShape> {
    match shape {
        Shape3::Box(b) => Box::new(OBox(*b)),
        Shape3::Sphere { center, radius } => Box::new(OSphere { center: *center, radius: *radius }),
        Shape3::Cylinder { center, radius, z } => Box::new(OCylinder { center: *center, radius: *radius, z: *z }),
        Shape3::Convex(p) => Box::new(OHull(p.clone())),
    }
}

#[test]
fn the_pairwise_functions_are_what_the_dispatch_calls() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..2000 {
        let s = Sample::random(&mut rng);
        let m = obstacle_centre(&mut rng, &s, 1.0);
        let (r, h) = (log_uniform(&mut rng, 0.05, 1.5), log_uniform(&mut rng, 0.05, 1.5));
        let b = [m[0] - r, m[1] - h, m[2] - r, m[0] + h, m[1] + r, m[2] + h];
        assert_eq!(intersects_box3(&s.e, &b), intersects_shape3(&s.e, &Shape3::Box(b)));
        assert_eq!(intersects_sphere(&s.e, m, r), intersects_shape3(&s.e, &Shape3::Sphere { center: m, radius: r }));
        let cyl = Shape3::Cylinder { center: [m[0], m[1]], radius: r, z: [m[2] - h, m[2] + h] };
        assert_eq!(intersects_cylinder(&s.e, [m[0], m[1]], r, [m[2] - h, m[2] + h]), intersects_shape3(&s.e, &cyl));
        let pts = shifted(&random_hull(&mut rng, r), m);
        assert_eq!(intersects_convex(&s.e, &pts), intersects_shape3(&s.e, &Shape3::Convex(pts.clone())));
    }
}

/// A random scene of 1000 obstacles of every kind, a quarter of them with a time window.
fn random_scene(rng: &mut ChaCha8Rng) -> Vec<Obstacle3> {
    (0..1000)
        .map(|_| {
            let m = [0, 1, 2].map(|_| rng.gen_range(-15.0..15.0));
            let size = log_uniform(rng, 0.05, 1.5);
            let shape = match rng.gen_range(0..4) {
                0 => Shape3::Box([
                    m[0] - size,
                    m[1] - 0.5 * size,
                    m[2] - size,
                    m[0] + size,
                    m[1] + 0.5 * size,
                    m[2] + 0.3 * size,
                ]),
                1 => Shape3::Sphere { center: m, radius: size },
                2 => Shape3::Cylinder { center: [m[0], m[1]], radius: size, z: [m[2] - size, m[2] + 2.0 * size] },
                _ => Shape3::Convex(shifted(&random_hull(rng, size), m)),
            };
            let time_window = rng.gen_bool(0.25).then(|| {
                let t0 = rng.gen_range(0.0..10.0);
                [t0, t0 + rng.gen_range(0.0..3.0)]
            });
            Obstacle3 { shape, time_window }
        })
        .collect()
}

#[test]
fn the_obstacle_index_agrees_with_the_brute_force_loop() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let obstacles = random_scene(&mut rng);
    let index = ObstacleIndex3::new(&obstacles);
    assert_eq!(index.len(), 1000);
    let (mut checks, mut brute_checks, mut contacts) = (0u64, 0u64, 0usize);
    for _ in 0..5_000 {
        let a0 = log_uniform(&mut rng, 0.1, 3.0);
        let s = Sample::new(
            [0, 1, 2].map(|_| rng.gen_range(-16.0..16.0)),
            [a0, a0 * log_uniform(&mut rng, 0.1, 1.0), a0 * log_uniform(&mut rng, 0.01, 0.1)],
            random_rotation(&mut rng),
        );
        let t0 = rng.gen_range(-1.0..11.0);
        let window = [t0, t0 + rng.gen_range(0.0..0.5)];
        let present = |o: &Obstacle3| o.time_window.is_none_or(|w| w[0] <= window[1] && window[0] <= w[1]);
        let brute: Vec<usize> = (0..obstacles.len())
            .filter(|&i| present(&obstacles[i]))
            .inspect(|_| brute_checks += 1)
            .filter(|&i| intersects_shape3(&s.e, &obstacles[i].shape))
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
        (0..1000).map(|_| (Sample::random(&mut rng), [rng.gen_range(0.0..10.0), rng.gen_range(10.0..11.0)])).collect();
    let shapes: Vec<Shape3> = obstacles.iter().take(200).map(|o| o.shape.clone()).collect();
    let (before, mut answers, mut more_checks) = (allocations(), 0usize, 0u64);
    for (s, window) in &queries {
        answers += usize::from(index.first_contact(&s.e, *window, &mut more_checks).is_some());
        for shape in &shapes {
            answers += usize::from(intersects_shape3(&s.e, shape)) + usize::from(inside_shape3(&s.e, shape));
        }
    }
    let allocated = allocations() - before;
    assert_eq!(allocated, 0, "{allocated} heap allocations in {} queries ({answers} answers)", queries.len());
    println!(
        "obstacle index: 5000 queries on 1000 obstacles, {contacts} with a contact; \
         {checks} narrow-phase tests against {brute_checks} for the brute-force loop"
    );
    assert!(contacts > 250 && contacts < 4750, "a mixed sample: {contacts} contacts");
    assert!(checks * 20 < brute_checks, "the broad phase prunes");
}

#[test]
fn grown_ellipsoids_contain_the_minkowski_sum() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..2000 {
        let s = Sample::random(&mut rng);
        let delta = log_uniform(&mut rng, 1e-4, 2.0);
        let g = s.e.grown(delta).expect("grown");
        // The grown ellipsoid's own P, by the 3×3 inverse (cofactors) of its Σ.
        let sg = g.shape();
        let cof = |i: usize, j: usize| {
            let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
            let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
            sg[r0][c0] * sg[r1][c1] - sg[r0][c1] * sg[r1][c0]
        };
        let det = (0..3).map(|j| sg[0][j] * cof(0, j)).sum::<f64>();
        let p: M = [0, 1, 2].map(|i| [0, 1, 2].map(|j| cof(j, i) / det));
        for _ in 0..64 {
            // A point of E ⊕ B(δ): a boundary point of E plus a vector of length δ.
            let (y, _) = s.boundary(random_unit(&mut rng));
            let z = sub(add(y, scale(random_unit(&mut rng), delta)), g.center());
            let level = dot(z, mul(&p, z));
            assert!(level <= 1.0 + 1e-9, "{s:?} δ {delta}: level {level}");
        }
        // Through the collision API: a sphere of radius δ at distance δ from E reaches into
        // E ⊕ B(δ) ⊆ grown.
        let (y, n) = s.boundary(random_unit(&mut rng));
        let far = add(y, scale(n, 2.0 * delta));
        assert!(intersects_sphere(&g, far, delta * (1.0 + 1e-6)), "{s:?} δ {delta}");
    }
}

#[test]
fn containment_against_the_oracles() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut box_inside, mut box_outside, mut sphere_inside, mut cylinder_inside) = (0, 0, 0, 0);
    for _ in 0..20_000 {
        let s = Sample::random(&mut rng);
        // Box: exact. The AABB half-widths from the generating parameters.
        let half = [0, 1, 2].map(|i| (0..3).map(|k| (s.a[k] * s.u[k][i]).powi(2)).sum::<f64>().sqrt());
        let reach = [0, 1, 2].map(|_| log_uniform(&mut rng, 0.9, 2.0));
        let off = [0, 1, 2].map(|_| rng.gen_range(-0.2..0.2));
        let b: [f64; 6] = [0, 1, 2, 3, 4, 5].map(|k| {
            let i = k % 3;
            let centre = s.c[i] + off[i] * half[i];
            if k < 3 {
                centre - reach[i] * half[i]
            } else {
                centre + reach[i] * half[i]
            }
        });
        let slack = (0..3)
            .map(|i| ((s.c[i] - b[i]) / half[i]).min((b[i + 3] - s.c[i]) / half[i]))
            .fold(f64::INFINITY, f64::min);
        let answer = inside_box3(&s.e, &b);
        if slack >= 1.0 + 1e-7 {
            assert!(answer, "{s:?} inside {b:?} (slack {slack})");
            box_inside += 1;
        } else if slack <= 1.0 - 1e-7 {
            assert!(!answer, "{s:?} not inside {b:?} (slack {slack})");
            box_outside += 1;
        }
        // Sphere and cylinder: sound. Whatever is reported inside has every sampled boundary
        // point inside; and an ellipsoid inside B(c, a₀) ⊆ the sphere is reported inside.
        let p = add(s.c, scale(random_unit(&mut rng), rng.gen_range(0.0..1.0) * s.a[0]));
        let r = (norm(sub(s.c, p)) + s.a[0]) * rng.gen_range(0.9..1.3);
        let answer = inside_sphere(&s.e, p, r);
        if answer {
            sphere_inside += 1;
            for _ in 0..32 {
                let (y, _) = s.boundary(random_unit(&mut rng));
                assert!(norm(sub(y, p)) <= r * (1.0 + 1e-12), "{s:?} in sphere {p:?} {r}");
            }
        }
        if (norm(sub(s.c, p)) + s.a[0]) * (1.0 + 1e-7) <= r {
            assert!(answer, "{s:?} in sphere {p:?} {r}");
        }
        let z = [s.c[2] - half[2] * rng.gen_range(0.9..1.5), s.c[2] + half[2] * rng.gen_range(0.9..1.5)];
        let answer = inside_cylinder(&s.e, [p[0], p[1]], r, z);
        if answer {
            cylinder_inside += 1;
            for _ in 0..32 {
                let (y, _) = s.boundary(random_unit(&mut rng));
                assert!((y[0] - p[0]).hypot(y[1] - p[1]) <= r * (1.0 + 1e-12) && z[0] <= y[2] && y[2] <= z[1], "{s:?}");
            }
        }
        // The dispatch agrees.
        assert_eq!(inside_shape3(&s.e, &Shape3::Box(b)), inside_box3(&s.e, &b));
        assert_eq!(inside_shape3(&s.e, &Shape3::Sphere { center: p, radius: r }), inside_sphere(&s.e, p, r));
    }
    println!("containment: {box_inside} surely inside the box, {box_outside} surely not, {sphere_inside} in the sphere, {cylinder_inside} in the cylinder");
    assert!(box_inside > 1000 && box_outside > 1000 && sphere_inside > 1000 && cylinder_inside > 1000);
}
