//! The general reference model, built from the spec's reference dynamics: it serves every
//! system that is neither the kinematic car nor linear (a car with a steering-angle state, a
//! unicycle with an acceleration and a turn-rate state, …).
//!
//! * **Propagation**: classical RK4 of the compiled reference dynamics with the input held,
//!   in sub-steps of at most [`MAX_SUBSTEP`] — the plan checker re-integrates each step with 16
//!   RK4 sub-steps and accepts `1e-6`; at these steps the two agree to far better.
//! * **Motion bounds**: an interval enclosure of the position's reference dynamics over the
//!   generator's region (its hull over the horizon): `|ṗ_r| ≤` the enclosure's magnitude. For a
//!   vehicle whose frame was recognised the velocity turns with the heading
//!   (`ṗ(θ) = R(σθ) ṗ(0)`, checked when the frame was recognised), so `|ṗ|` is bounded at zero
//!   heading; the heading's rate by the enclosure of its dynamics; the height's rate, for a
//!   system whose frame has one, by the enclosure of its dynamics. These hold while the
//!   reference stays in the region, which every planner checks at every sample.
//! * **Steering**: a control sampler. From a state, [`CANDIDATES`] held inputs — the centre
//!   of the region's input box, its corners in turn, and uniform samples — are each propagated
//!   coarsely for the time the edge's length takes at the top speed (stopping where the
//!   reference leaves the region), and the one that ends nearest the target position (in
//!   space, with the height, when the target has one) is kept. There is no exact steering between states
//!   ([`ReferenceModel::connect`] is `None`): shortcutting and waypoint chaining, which need
//!   it, leave such a model's paths as the tree found them or refuse it.

use super::{ModelError, Motion, Phase, ReferenceModel, RegionIndex, SteerOptions, Target};
use funnel_core::frame::FrameOrigin;
use funnel_core::{FunnelGenerator, HeadingConvention, Interval, System};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Longest RK4 sub-step of a propagation, seconds.
pub const MAX_SUBSTEP: f64 = 0.01;

/// Held inputs tried per steering call.
pub const CANDIDATES: usize = 8;

/// Most states the general model propagates without allocating.
const STACK_STATES: usize = 16;

/// Coarse RK4 steps of a candidate's propagation.
const COARSE_STEPS: usize = 6;

/// The general reference model (see the module doc).
#[derive(Debug)]
pub struct GeneralModel {
    system: System,
    plane: [usize; 2],
    /// The height state, for a system whose frame has a third position state.
    height: Option<usize>,
    heading: Option<(usize, HeadingConvention)>,
    regions: Vec<RegionIndex>,
    /// Per generator, the input box `(lo, hi)`.
    inputs: Vec<(Vec<f64>, Vec<f64>)>,
    motion: Vec<Motion>,
}

impl GeneralModel {
    /// The model of `system` with the regions of `generators`. Fails when a region leaves a
    /// reference input unbounded (a control sampler needs a box).
    pub fn new(system: &System, generators: &[FunnelGenerator]) -> Result<Self, ModelError> {
        let frame = system.frame();
        let plane = system.position_plane();
        let height = super::height_state(system);
        let heading = frame.and_then(|f| f.heading.map(|h| (h.state, h.convention)));
        let equivariant = frame.is_some_and(|f| f.origin == FrameOrigin::Recognised) && heading.is_some();
        let r = &system.reference;
        let mut regions = Vec::new();
        let mut inputs = Vec::new();
        let mut motion = Vec::new();
        for (gi, g) in generators.iter().enumerate() {
            let region = RegionIndex::new(g);
            let hull = region.hull();
            let err = |message: String| ModelError::Region { index: gi, name: g.name.clone(), message };
            let mut lo = Vec::new();
            let mut hi = Vec::new();
            for name in &r.inputs {
                let iv = hull.get(name).filter(|iv| iv.lo.is_finite() && iv.hi.is_finite()).ok_or_else(|| {
                    err(format!("the region does not bound the reference input `{name}`, which the planner samples"))
                })?;
                lo.push(iv.lo);
                hi.push(iv.hi);
            }
            let unbounded = Interval::new(f64::NEG_INFINITY, f64::INFINITY);
            let value = |name: &str| -> Option<Interval> {
                if equivariant && heading.is_some_and(|(h, _)| r.states[h] == name) {
                    return Some(Interval::point(0.0));
                }
                Some(hull.get(name).unwrap_or(unbounded))
            };
            let mag = |k: usize| -> f64 {
                r.dynamics[k].eval_interval(&value).map_or(f64::INFINITY, |iv| {
                    let m = iv.lo.abs().max(iv.hi.abs());
                    if m.is_nan() {
                        f64::INFINITY
                    } else {
                        m
                    }
                })
            };
            let speed = mag(plane[0]).hypot(mag(plane[1]));
            let turn = match heading {
                Some((h, _)) => {
                    let all = |name: &str| Some(hull.get(name).unwrap_or(unbounded));
                    r.dynamics[h].eval_interval(&all).map_or(f64::INFINITY, |iv| iv.lo.abs().max(iv.hi.abs()))
                }
                None => 0.0,
            };
            regions.push(region);
            inputs.push((lo, hi));
            let climb = height.map_or(0.0, mag);
            motion.push(Motion { speed, turn: if turn.is_nan() { f64::INFINITY } else { turn }, climb });
        }
        Ok(Self { system: system.clone(), plane, height, heading, regions, inputs, motion })
    }

    /// RK4 with the input held, `n` equal sub-steps over `h`. No heap allocation for up to
    /// [`STACK_STATES`] states.
    fn rk4(&self, x: &mut [f64], u: &[f64], h: f64, n: usize) {
        let dim = x.len();
        if dim <= STACK_STATES {
            let mut buf = [0.0; 5 * STACK_STATES];
            self.rk4_in(x, u, h, n, &mut buf[..5 * dim]);
        } else {
            self.rk4_in(x, u, h, n, &mut vec![0.0; 5 * dim]);
        }
    }

    fn rk4_in(&self, x: &mut [f64], u: &[f64], h: f64, n: usize, buf: &mut [f64]) {
        let dim = x.len();
        let (k1, rest) = buf.split_at_mut(dim);
        let (k2, rest) = rest.split_at_mut(dim);
        let (k3, rest) = rest.split_at_mut(dim);
        let (k4, tmp) = rest.split_at_mut(dim);
        let dt = h / n as f64;
        for _ in 0..n {
            self.system.f_ref(x, u, k1);
            for i in 0..dim {
                tmp[i] = x[i] + 0.5 * dt * k1[i];
            }
            self.system.f_ref(tmp, u, k2);
            for i in 0..dim {
                tmp[i] = x[i] + 0.5 * dt * k2[i];
            }
            self.system.f_ref(tmp, u, k3);
            for i in 0..dim {
                tmp[i] = x[i] + dt * k3[i];
            }
            self.system.f_ref(tmp, u, k4);
            for i in 0..dim {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }

    /// The `k`-th candidate input of generator `g`: the box's centre, then (for the first
    /// `2^m` candidates) a corner or a uniform sample by turns, then uniform samples.
    fn candidate(&self, g: usize, k: usize, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        let (lo, hi) = &self.inputs[g];
        let m = lo.len();
        if k == 0 {
            for j in 0..m {
                out[j] = 0.5 * (lo[j] + hi[j]);
            }
            return;
        }
        self.sample_input(g, rng, out);
        if k <= 1usize << m.min(16) && rng.gen_bool(0.5) {
            for j in 0..m {
                out[j] = if (k - 1) >> j & 1 == 1 { hi[j] } else { lo[j] };
            }
        }
    }
}

impl ReferenceModel for GeneralModel {
    fn kind(&self) -> &'static str {
        "general"
    }

    fn plane(&self) -> [usize; 2] {
        self.plane
    }

    fn heading(&self) -> Option<usize> {
        self.heading.map(|(h, _)| h)
    }

    fn height(&self) -> Option<usize> {
        self.height
    }

    fn direction(&self, x: &[f64]) -> [f64; 2] {
        match self.heading {
            Some((h, conv)) => conv.axes(x[h]).0,
            None => [0.0, 0.0],
        }
    }

    fn direction_at(&self, a: f64) -> [f64; 2] {
        match self.heading {
            Some((_, conv)) => conv.axes(a).0,
            None => [a.cos(), a.sin()],
        }
    }

    fn angle_of(&self, d: [f64; 2]) -> f64 {
        match self.heading {
            Some((_, conv)) => conv.heading_of(d),
            None => d[1].atan2(d[0]),
        }
    }

    fn propagate(&self, x: &mut [f64], u: &[f64], h: f64) {
        let n = (h / MAX_SUBSTEP).ceil().max(1.0) as usize;
        self.rk4(x, u, h, n);
    }

    fn top_motion(&self, g: usize) -> Motion {
        self.motion[g]
    }

    fn sample_input(&self, g: usize, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        let (lo, hi) = &self.inputs[g];
        super::uniform_in(lo, hi, rng, out);
    }

    fn chord_margins(&self, _g: usize, _h: f64) -> Vec<f64> {
        // No bound on ẍ_r is derived for a general model: shell boxes cannot be used with it.
        vec![f64::INFINITY; self.system.n_states()]
    }

    fn steer(
        &self,
        g: usize,
        from: &[f64],
        target: &Target,
        opts: &SteerOptions,
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Phase>> {
        // In a 3D scene (a target height, and a height state to reach it with) the edge's
        // length is travelled in space.
        let height = self.height.zip(target.height);
        let m = self.motion[g];
        let top = if height.is_some() { m.speed3() } else { m.speed };
        if !(top.is_finite() && top > 0.0) {
            return None;
        }
        let duration = opts.max_len / top;
        let m = self.system.reference.inputs.len();
        let mut u = vec![0.0; m];
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut x = from.to_vec();
        let hc = duration / COARSE_STEPS as f64;
        for k in 0..CANDIDATES {
            self.candidate(g, k, rng, &mut u);
            x.copy_from_slice(from);
            let mut moved = false;
            for _ in 0..COARSE_STEPS {
                let mut y = x.clone();
                self.rk4(&mut y, &u, hc, 1);
                if !self.regions[g].contains(&y, &u, 0.0, 1e-9) {
                    break;
                }
                x = y;
                moved = true;
            }
            if !moved {
                continue;
            }
            // Nearest to the target position: asked to arrive in a sampled direction as well,
            // a model without exact steering loops, and its plans get longer (the steering
            // car's slalom, docs/BENCHMARKS.md "Choices made by measurement").
            let p = self.position(&x);
            let dz = height.map_or(0.0, |(z, h)| x[z] - h);
            let cost = (p[0] - target.position[0]).powi(2) + (p[1] - target.position[1]).powi(2) + dz * dz;
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, u.clone()));
            }
        }
        let (_, input) = best?;
        let steps = (duration / opts.max_dt).ceil().max(1.0) as usize;
        Some(vec![Phase { input, dt: duration / steps as f64, steps }])
    }
}
