//! Linear time-invariant reference models `ẋ_r = A x_r + B u_r`, recognised from what the
//! system's reference dynamics compute, and their exact zero-order-hold discretisation.
//!
//! Recognition evaluates the compiled reference dynamics `f_r` at the origin (which must give
//! zero: no drift term) and at the unit vectors of `(x_r, u_r)`, which gives the columns of
//! `[A B]`, then confirms `f_r(x, u) = A x + B u` at random points of several scales to a
//! relative `1e-9`. A model that fails any of this is refused with the reason (the point and
//! the mismatch). Random points from a fixed seed: recognition is deterministic.
//!
//! Discretisation with the input held over a step `h`: `x_{k+1} = Φ x_k + Γ u_k` with
//! `Φ = e^{Ah}` and `Γ = ∫₀ʰ e^{As} ds B`, both read off the augmented exponential
//! `exp(h [[A, B], [0, 0]]) = [[Φ, Γ], [0, I]]`.
//!
//! **Steering** ([`LinearReference`]) is exact: over `N` steps of `h` the end state is
//! `x_N = Φᴺ x_0 + G u`, `G = [Φᴺ⁻¹Γ … ΦΓ Γ]`, so the held inputs of least energy that reach a
//! state `x*` are `u = Gᵀ(GGᵀ)⁻¹(x* − Φᴺ x_0)` (`G` has full row rank when the pair is
//! controllable and `N m ≥ n`). The steering tries horizons from the shortest the region's speed
//! allows upwards and keeps the first whose inputs lie in the region's input box. Towards a
//! workspace target the wanted state is the start with the position at the target and the
//! other states moved least (in norm) so that the position's rate `(Ax)_p` is the wanted
//! velocity.

use super::{Motion, Phase, ReferenceModel, SteerOptions, Target};
use crate::reference_box::ReferenceBox;
use funnel_core::{FunnelGenerator, System};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::{Arc, Mutex};

/// Relative tolerance of the linearity check.
pub(crate) const LINEARITY_TOL: f64 = 1e-9;

/// A linear time-invariant reference model `ẋ_r = A x_r + B u_r`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `A`, `n × n`.
    pub a: DMatrix<f64>,
    /// `B`, `n × m`.
    pub b: DMatrix<f64>,
}

/// The exact zero-order-hold discretisation of a [`LinearModel`] at step `h`.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretisation {
    /// The step `h`, seconds.
    pub h: f64,
    /// `Φ = e^{Ah}`.
    pub phi: DMatrix<f64>,
    /// `Γ = ∫₀ʰ e^{As} ds B`.
    pub gamma: DMatrix<f64>,
}

impl LinearModel {
    /// Recognises the system's reference model as linear, or says why it is not.
    pub fn detect(system: &System) -> Result<Self, String> {
        let n = system.n_states();
        let m = system.reference.inputs.len();
        let f = |x: &[f64], u: &[f64]| {
            let mut out = vec![0.0; n];
            system.f_ref(x, u, &mut out);
            out
        };
        let (x0, u0) = (vec![0.0; n], vec![0.0; m]);
        let f0 = f(&x0, &u0);
        if let Some((i, v)) = f0.iter().enumerate().find(|(_, v)| **v != 0.0) {
            return Err(format!(
                "the reference dynamics of `{}` are not linear: d{}/dt = {v} at the origin (a drift term)",
                system.name, system.reference.states[i]
            ));
        }
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        for j in 0..n {
            let mut x = x0.clone();
            x[j] = 1.0;
            a.set_column(j, &nalgebra::DVector::from_vec(f(&x, &u0)));
        }
        for j in 0..m {
            let mut u = u0.clone();
            u[j] = 1.0;
            b.set_column(j, &nalgebra::DVector::from_vec(f(&x0, &u)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(0x11ea7);
        for k in 0..64 {
            let scale = [0.1, 1.0, 3.0, 10.0][k % 4];
            let x: Vec<f64> = (0..n).map(|_| scale * rng.gen_range(-1.0..1.0)).collect();
            let u: Vec<f64> = (0..m).map(|_| scale * rng.gen_range(-1.0..1.0)).collect();
            let got = f(&x, &u);
            let lin = &a * nalgebra::DVector::from_column_slice(&x) + &b * nalgebra::DVector::from_column_slice(&u);
            let size = 1.0 + got.iter().chain(lin.iter()).fold(0.0f64, |s, v| s.max(v.abs()));
            if let Some(i) = (0..n).find(|&i| {
                let err = (got[i] - lin[i]).abs();
                err.is_nan() || err > LINEARITY_TOL * size
            }) {
                return Err(format!(
                    "the reference dynamics of `{}` are not linear: at x_r = {x:?}, u_r = {u:?}, d{}/dt = {} but A x_r + B u_r gives {}",
                    system.name, system.reference.states[i], got[i], lin[i]
                ));
            }
        }
        Ok(Self { a, b })
    }

    /// How far the reference can leave the chord between two samples `h` apart, per state:
    /// `m_i = (h²/8)·M_i` with `M_i = Σ_j |(A²)_ij| max|x_j| + Σ_j |(AB)_ij| max|u_j| ≥ |ẍ_i|`
    /// over the box `lo ≤ (x, u) ≤ hi` (`∞` where the box does not bound `ẍ_i`). A `C²`
    /// function with `|ẍ| ≤ M` deviates from the chord between its end values by at most
    /// `M s(h−s)/2 ≤ M h²/8`.
    pub fn chord_margins(&self, lo: &[f64], hi: &[f64], h: f64) -> Vec<f64> {
        let (n, m) = (self.n(), self.m());
        let a2 = &self.a * &self.a;
        let ab = &self.a * &self.b;
        (0..n)
            .map(|i| {
                let coef = (0..n).map(|j| a2[(i, j)]).chain((0..m).map(|j| ab[(i, j)]));
                let acc: f64 = coef
                    .zip(lo.iter().zip(hi))
                    .map(|(r, (l, u))| if r == 0.0 { 0.0 } else { r.abs() * l.abs().max(u.abs()) })
                    .sum();
                if acc.is_finite() {
                    h * h / 8.0 * acc
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }

    /// The exact zero-order-hold discretisation at step `h > 0`.
    pub fn discretise(&self, h: f64) -> Discretisation {
        let (n, m) = (self.n(), self.m());
        let mut aug = DMatrix::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(h * &self.a));
        aug.view_mut((0, n), (n, m)).copy_from(&(h * &self.b));
        let e = aug.exp();
        Discretisation { h, phi: e.view((0, 0), (n, n)).into_owned(), gamma: e.view((0, n), (n, m)).into_owned() }
    }
}

impl Discretisation {
    /// One step in place, `x ← Φ x + Γ u`, without allocating for up to 16 states.
    pub fn step_in_place(&self, x: &mut [f64], u: &[f64]) {
        let n = self.phi.nrows();
        let mut stack = [0.0; 16];
        let mut heap = Vec::new();
        let old: &mut [f64] = if n <= 16 {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        old.copy_from_slice(&x[..n]);
        for (i, xi) in x.iter_mut().enumerate().take(n) {
            *xi = (0..n).map(|j| self.phi[(i, j)] * old[j]).sum::<f64>()
                + (0..u.len()).map(|j| self.gamma[(i, j)] * u[j]).sum::<f64>();
        }
    }

    /// One step: `Φ x + Γ u`.
    pub fn step(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let n = self.phi.nrows();
        (0..n)
            .map(|i| {
                (0..n).map(|j| self.phi[(i, j)] * x[j]).sum::<f64>()
                    + (0..u.len()).map(|j| self.gamma[(i, j)] * u[j]).sum::<f64>()
            })
            .collect()
    }
}

/// The longest horizon, in steps, that steering solves for (a bound on its work).
pub const MAX_STEER_STEPS: usize = 4000;

/// A linear reference model with each generator's box: the [`ReferenceModel`] of the point
/// robot, the pendulum's double integrator and every other linear reference.
#[derive(Debug)]
pub struct LinearReference {
    model: LinearModel,
    plane: [usize; 2],
    /// The height state, for a system whose frame has a third position state.
    height: Option<usize>,
    boxes: Vec<ReferenceBox>,
    motion: Vec<Motion>,
    /// Discretisations by step, the last few used.
    cache: Mutex<Vec<(u64, Arc<Discretisation>)>>,
    /// Steering tables by step, the last few used.
    tables: Mutex<Vec<(u64, Arc<SteerTables>)>>,
}

/// What least-energy steering needs of a step `h` that does not depend on the states: the
/// blocks `B_k = Φᵏ Γ` (row-major `n × m` each), the Gramians `W_{k+1} = Σ_{j≤k} B_j B_jᵀ` and
/// the powers `Φ^{k+1}` (row-major `n × n` each), `k = 0 … len − 1`. Steering from many states
/// with one step (the RRT's, the shortcutter's) builds them once instead of once per edge, and
/// a horizon costs its own inputs only.
#[derive(Debug)]
struct SteerTables {
    len: usize,
    blocks: Vec<f64>,
    grams: Vec<f64>,
    powers: Vec<f64>,
}

impl SteerTables {
    fn new(d: &Discretisation, len: usize) -> Self {
        let (phi, gamma) = (&d.phi, &d.gamma);
        let (nx, m) = (phi.nrows(), gamma.ncols());
        let mut blocks = vec![0.0; len * nx * m];
        let mut grams = vec![0.0; len * nx * nx];
        for i in 0..nx {
            for j in 0..m {
                blocks[i * m + j] = gamma[(i, j)];
            }
        }
        let mut gram = vec![0.0; nx * nx];
        let mut powers = vec![0.0; len * nx * nx];
        let mut power: Vec<f64> = (0..nx * nx).map(|r| phi[(r / nx, r % nx)]).collect();
        for k in 0..len {
            if k > 0 {
                power =
                    (0..nx * nx).map(|r| (0..nx).map(|l| phi[(r / nx, l)] * power[l * nx + r % nx]).sum()).collect();
            }
            powers[k * nx * nx..(k + 1) * nx * nx].copy_from_slice(&power);
            if k > 0 {
                let (done, rest) = blocks.split_at_mut(k * nx * m);
                let prev = &done[(k - 1) * nx * m..];
                for i in 0..nx {
                    for j in 0..m {
                        rest[i * m + j] = (0..nx).map(|l| phi[(i, l)] * prev[l * m + j]).sum();
                    }
                }
            }
            let bk = &blocks[k * nx * m..(k + 1) * nx * m];
            for i in 0..nx {
                for l in 0..nx {
                    gram[i * nx + l] += (0..m).map(|j| bk[i * m + j] * bk[l * m + j]).sum::<f64>();
                }
            }
            grams[k * nx * nx..(k + 1) * nx * nx].copy_from_slice(&gram);
        }
        Self { len, blocks, grams, powers }
    }
}

impl LinearReference {
    /// The model with the boxes of `generators`' regions (at `t = 0`; their hull over a
    /// horizon for the motion bounds). `Ok(None)` never happens today; the option leaves room
    /// for models this kind declines.
    pub fn new(
        model: LinearModel,
        system: &System,
        generators: &[FunnelGenerator],
    ) -> Result<Option<Self>, super::ModelError> {
        let plane = system.position_plane();
        let height = super::height_state(system);
        let mut boxes = Vec::new();
        let mut motion = Vec::new();
        for g in generators {
            let hull = funnel_core::Region::constant(&g.region.hull());
            let b = ReferenceBox::of(g, &hull);
            // |ṗ_i| ≤ Σ_j |A_ij| max|x_j| + Σ_j |B_ij| max|u_j| over the region's hull.
            let rate = |i: usize| -> f64 {
                let mag = |lo: f64, hi: f64| lo.abs().max(hi.abs());
                let xs = (0..model.n()).map(|j| (model.a[(i, j)], mag(b.state_lo[j], b.state_hi[j])));
                let us = (0..model.m()).map(|j| (model.b[(i, j)], mag(b.input_lo[j], b.input_hi[j])));
                xs.chain(us).map(|(c, m)| if c == 0.0 { 0.0 } else { c.abs() * m }).sum()
            };
            let climb = height.map_or(0.0, rate);
            motion.push(Motion { speed: rate(plane[0]).hypot(rate(plane[1])), turn: 0.0, climb });
            boxes.push(ReferenceBox::of(g, &g.region));
        }
        Ok(Some(Self {
            model,
            plane,
            height,
            boxes,
            motion,
            cache: Mutex::new(Vec::new()),
            tables: Mutex::new(Vec::new()),
        }))
    }

    /// The steering tables of the step `d.h` for horizons up to `n_max` steps, cached beside the
    /// discretisation (built again, twice as long, when a longer horizon is asked for).
    fn tables(&self, d: &Discretisation, n_max: usize) -> Arc<SteerTables> {
        let key = d.h.to_bits();
        let mut cache = self.tables.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, t)) = cache.iter().find(|(k, t)| *k == key && t.len >= n_max) {
            return t.clone();
        }
        let len = n_max.max(64).next_power_of_two().min(MAX_STEER_STEPS.max(n_max));
        let t = Arc::new(SteerTables::new(d, len));
        cache.retain(|(k, _)| *k != key);
        if cache.len() >= 8 {
            cache.remove(0);
        }
        cache.push((key, t.clone()));
        t
    }

    /// The exact discretisation at step `h`, cached.
    fn disc(&self, h: f64) -> Arc<Discretisation> {
        let key = h.to_bits();
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, d)) = cache.iter().find(|(k, _)| *k == key) {
            return d.clone();
        }
        let d = Arc::new(self.model.discretise(h));
        if cache.len() >= 8 {
            cache.remove(0);
        }
        cache.push((key, d.clone()));
        d
    }

    /// The held inputs of least energy from `x0` to `x1` in steps of `h`, for the first of the
    /// `horizons` (numbers of steps, increasing) whose inputs lie in generator `g`'s input box;
    /// with `clip`, the last horizon's inputs clipped into the box instead (they then no longer
    /// reach `x1` exactly, but head for it).
    ///
    /// The blocks `B_k = Φᵏ Γ` and the Gramians `W_N = Σ_{k<N} B_k B_kᵀ` of every horizon depend
    /// on the step alone and are kept ([`SteerTables`]): the inputs of least energy over `N`
    /// steps are `u_k = B_{N−1−k}ᵀ W_N⁻¹ (x1 − Φᴺ x0)`.
    fn least_energy(
        &self,
        g: usize,
        x0: &[f64],
        x1: &[f64],
        h: f64,
        horizons: &[usize],
        clip: bool,
    ) -> Option<Vec<Vec<f64>>> {
        let (nx, m) = (self.model.n(), self.model.m());
        let n_max = horizons.iter().copied().max().unwrap_or(0);
        if n_max == 0 || n_max > MAX_STEER_STEPS || !(h > 0.0 && h.is_finite()) {
            return None;
        }
        let d = self.disc(h);
        let tables = self.tables(&d, n_max);
        let (blocks, grams, powers) = (&tables.blocks, &tables.grams, &tables.powers);
        let mut u = vec![0.0; m];
        let b = &self.boxes[g];
        let tol = 1e-9;
        let last = horizons.len() - 1;
        let mut sorted: Vec<usize> = horizons.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        for n in sorted {
            let k = n - 1;
            let gram = &grams[k * nx * nx..(k + 1) * nx * nx];
            let Some(which) = horizons.iter().position(|&hz| hz == n) else { continue };
            if n * m < nx {
                continue;
            }
            // Φᴺ x0.
            let power = &powers[k * nx * nx..(k + 1) * nx * nx];
            let free: Vec<f64> = (0..nx).map(|i| (0..nx).map(|l| power[i * nx + l] * x0[l]).sum()).collect();
            let r = DVector::from_iterator(nx, x1.iter().zip(&free).map(|(a, b)| a - b));
            let Some(chol) = DMatrix::from_row_slice(nx, nx, gram).cholesky() else { continue };
            let y = chol.solve(&r);
            // u_s = B_{n−1−s}ᵀ y, written into `out`.
            let input = |s: usize, out: &mut [f64]| {
                let bk = &blocks[(n - 1 - s) * nx * m..(n - s) * nx * m];
                for (j, o) in out.iter_mut().enumerate() {
                    *o = (0..nx).map(|i| bk[i * m + j] * y[i]).sum();
                }
            };
            if !y.iter().all(|v| v.is_finite()) {
                return None;
            }
            // Scan the inputs first without keeping them, to the first that leaves the input
            // box: most horizons do not fit, and the kept inputs are the edge's only allocation.
            let clipped = clip && which == last;
            let (mut finite, mut fits) = (true, true);
            for s in 0..n {
                input(s, &mut u);
                finite &= u.iter().all(|v| v.is_finite());
                fits &= u.iter().enumerate().all(|(j, v)| *v >= b.input_lo[j] + tol && *v <= b.input_hi[j] - tol);
                if !(fits || clipped) {
                    break;
                }
            }
            if !finite {
                return None;
            }
            if !(fits || clipped) {
                continue;
            }
            let mut steps: Vec<Vec<f64>> = (0..n)
                .map(|s| {
                    input(s, &mut u);
                    u.clone()
                })
                .collect();
            if fits {
                return Some(steps);
            }
            if clipped {
                for uk in &mut steps {
                    for (j, v) in uk.iter_mut().enumerate() {
                        *v = v.clamp(b.input_lo[j] + tol, b.input_hi[j] - tol);
                    }
                }
                return Some(steps);
            }
        }
        None
    }

    /// The state a target asks for: `from` with the position states `pos` at `position` and
    /// the other states changed least so that the position's rate is `velocity` (both aligned
    /// with `pos`: the plane's two states, and the height in a 3D scene).
    fn target_state(&self, from: &[f64], pos: &[usize], position: &[f64], velocity: &[f64]) -> Vec<f64> {
        let nx = self.model.n();
        let mut x = from.to_vec();
        for (&i, &p) in pos.iter().zip(position) {
            x[i] = p;
        }
        let free: Vec<usize> = (0..nx).filter(|i| !pos.contains(i)).collect();
        if free.is_empty() {
            return x;
        }
        // (A x)_p = v over the free states: A_pf x_f = v − A_pp x_p, least-norm change.
        let rows = DMatrix::from_fn(pos.len(), free.len(), |r, c| self.model.a[(pos[r], free[c])]);
        let now = DVector::from_fn(pos.len(), |r, _| (0..nx).map(|j| self.model.a[(pos[r], j)] * x[j]).sum::<f64>());
        let want = DVector::from_column_slice(velocity) - now;
        if let Ok(dx) = rows.clone().svd(true, true).solve(&want, 1e-12) {
            for (c, &i) in free.iter().enumerate() {
                x[i] += dx[c];
            }
        }
        x
    }

    fn phases_of(inputs: Vec<Vec<f64>>, h: f64) -> Vec<Phase> {
        let mut out: Vec<Phase> = Vec::new();
        for u in inputs {
            match out.last_mut() {
                Some(p) if p.input == u => p.steps += 1,
                _ => out.push(Phase { input: u, dt: h, steps: 1 }),
            }
        }
        out
    }
}

impl ReferenceModel for LinearReference {
    fn kind(&self) -> &'static str {
        "linear"
    }

    fn plane(&self) -> [usize; 2] {
        self.plane
    }

    fn heading(&self) -> Option<usize> {
        None
    }

    fn height(&self) -> Option<usize> {
        self.height
    }

    fn direction(&self, x: &[f64]) -> [f64; 2] {
        let rate = |i: usize| (0..self.model.n()).map(|j| self.model.a[(i, j)] * x[j]).sum::<f64>();
        let v = [rate(self.plane[0]), rate(self.plane[1])];
        let s = v[0].hypot(v[1]);
        if s > 1e-9 {
            [v[0] / s, v[1] / s]
        } else {
            [0.0, 0.0]
        }
    }

    fn propagate(&self, x: &mut [f64], u: &[f64], h: f64) {
        let d = self.disc(h);
        d.step_in_place(x, u);
    }

    fn top_motion(&self, g: usize) -> Motion {
        self.motion[g]
    }

    fn chord_margins(&self, g: usize, h: f64) -> Vec<f64> {
        let (lo, hi) = self.boxes[g].stacked();
        self.model.chord_margins(&lo, &hi, h)
    }

    fn steer(
        &self,
        g: usize,
        from: &[f64],
        target: &Target,
        opts: &SteerOptions,
        _rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Phase>> {
        // The position states the target fixes: the plane's, and the height in a 3D scene.
        let mut pos = vec![self.plane[0], self.plane[1]];
        let mut wanted = vec![target.position[0], target.position[1]];
        if let (Some(z), Some(h)) = (self.height, target.height) {
            pos.push(z);
            wanted.push(h);
        }
        let delta: Vec<f64> = pos.iter().zip(&wanted).map(|(&i, &w)| w - from[i]).collect();
        let dist = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
        if dist.is_nan() || dist <= 1e-9 {
            return None;
        }
        // Cut the target at the edge's length, and travel at the cruise speed (or a share of the
        // region's top speed) towards it.
        let reach = dist.min(opts.max_len);
        let goal: Vec<f64> = pos.iter().zip(&delta).map(|(&i, d)| from[i] + d * reach / dist).collect();
        let m = self.motion[g];
        let top = if pos.len() == 3 { m.speed3() } else { m.speed };
        let speed = opts.cruise_speed.unwrap_or(0.5 * top).min(0.9 * top);
        // Arrive moving along the line from the start: a sampled direction of arrival would
        // make the least-energy path loop for a model that has no heading to reach.
        let velocity: Vec<f64> = delta.iter().map(|d| speed * d / dist).collect();
        let x1 = self.target_state(from, &pos, &goal, &velocity);
        let h = opts.max_dt;
        if !(top.is_finite() && top > 0.0) {
            return None;
        }
        let shortest = (reach / top / h).ceil().clamp(2.0, (MAX_STEER_STEPS / 5) as f64);
        let horizons: Vec<usize> = [1.0, 1.5, 2.25, 3.4, 5.0].iter().map(|k| (shortest * k).ceil() as usize).collect();
        if let Some(u) = self.least_energy(g, from, &x1, h, &horizons, false) {
            return Some(Self::phases_of(u, h));
        }
        // No horizon fits the input box: the inputs clipped into it still head for the target.
        let n = (shortest * 2.25).ceil() as usize;
        self.least_energy(g, from, &x1, h, &[n], true).map(|u| Self::phases_of(u, h))
    }

    fn connect(&self, g: usize, from: &[f64], to: &[f64], max_dt: f64, within: f64) -> Option<Vec<Phase>> {
        let n_max = (within / max_dt).floor().min(MAX_STEER_STEPS as f64) as usize;
        if n_max < 2 {
            return None;
        }
        // The fastest of a few horizons whose inputs fit, faster than `within`.
        let horizons: Vec<usize> =
            [0.4, 0.55, 0.7, 0.85].iter().map(|f| ((n_max as f64) * f).floor().max(1.0) as usize).collect();
        self.least_energy(g, from, to, max_dt, &horizons, false).map(|u| Self::phases_of(u, max_dt))
    }

    fn linear(&self) -> Option<&LinearModel> {
        Some(&self.model)
    }

    fn sample_input(&self, g: usize, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        let b = &self.boxes[g];
        super::uniform_in(&b.input_lo, &b.input_hi, rng, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pendulum_reference_is_a_double_integrator_discretised_exactly() {
        let sys = System::builtin("pendulum").unwrap();
        let lm = LinearModel::detect(&sys).unwrap();
        assert_eq!(lm.a, DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]));
        assert_eq!(lm.b, DMatrix::from_row_slice(2, 1, &[0.0, 1.0]));
        for h in [0.01, 0.05, 0.1, 0.37] {
            let d = lm.discretise(h);
            let phi = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
            let gamma = DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h]);
            assert!((&d.phi - phi).abs().max() <= 1e-14, "{h}: {}", d.phi);
            assert!((&d.gamma - gamma).abs().max() <= 1e-14, "{h}: {}", d.gamma);
        }
    }

    #[test]
    fn a_nonlinear_reference_is_refused_with_the_reason() {
        let sys = System::builtin("bicycle").unwrap();
        let e = LinearModel::detect(&sys).unwrap_err();
        assert!(e.contains("not linear") && e.contains("bicycle"), "{e}");
    }
}
