//! The kinematic car reference model, `ṗ_r = v_r t(θ_r)`, `θ̇_r = (v_r / l) u_steer`,
//! `v̇_r = u_accel`, with the direction of travel `t(θ)` of the system's heading convention
//! (heading from +x counter-clockwise, from +y clockwise as in the paper, …;
//! [`funnel_core::frame`]) and the four states in any order.
//!
//! Its path geometry does not depend on the speed: the curvature is `κ = u_steer / l` (the
//! heading's rate per metre). So a reference is a curvature-bounded path, `|κ| ≤ κ_max = p / l`
//! for a region `|u_steer| ≤ p`, traversed with any speed profile the region allows
//! (`v_r ∈ [v_lo, v_hi]`, `u_accel ∈ [a_lo, a_hi]`). The steering is therefore exact and closed
//! form: the shortest curvature-bounded path (Dubins: three pieces of curvature `−κ_max`, `0`
//! or `κ_max`) with a speed ramp at the acceleration bound, cut into phases of constant inputs.
//!
//! Under a held input `(a, u)` over `h` the arc length is `σ = v h + a h²/2` and the motion is
//! an arc of curvature `κ = u / l`: with `φ = κσ`, `Δp = σ sinc(φ/2) t(θ + φ/2)` (the chord
//! points along the heading at the arc's middle), `Δθ = φ`, `Δv = a h` (exact;
//! `sinc(z) = sin z / z`).

use super::{Motion, Phase, PoseConnection, ReferenceModel, RegionIndex, SteerOptions, Target};
use dubins_paths::f64::{DubinsPath, PosRot};
use dubins_paths::{PathType, SegmentType};
use funnel_core::{FunnelGenerator, HeadingConvention, Region, System};
use rand_chacha::ChaCha8Rng;

/// Where the car's variables sit in the system's reference states and inputs, its length and
/// its heading convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarModel {
    /// Indices of `x_r, y_r, θ_r, v_r` among the reference states.
    pub state: [usize; 4],
    /// Indices of the acceleration and the steering input among the reference inputs.
    pub input: [usize; 2],
    /// Number of reference inputs.
    pub n_inputs: usize,
    /// The wheelbase `l` in `θ̇_r = (v_r / l) u_steer`.
    pub length: f64,
    /// The heading convention.
    pub convention: HeadingConvention,
}

impl CarModel {
    /// Recognises the kinematic car in a system's reference model: four reference states — the
    /// frame's position and heading, and one more, the speed — and two inputs, whose dynamics
    /// agree with the car's to 1e-12 at a spread of test points (the model is defined by what
    /// it computes, not by its text).
    pub fn detect(system: &System) -> Option<Self> {
        let (n, m) = (system.reference.states.len(), system.reference.inputs.len());
        if n != 4 || m != 2 {
            return None;
        }
        let frame = system.frame()?;
        let heading = frame.heading?;
        let [ix, iy] = frame.plane();
        let it = heading.state;
        let iv = (0..4).find(|i| ![ix, iy, it].contains(i))?;
        let conv = heading.convention;
        let mut f = [0.0; 4];
        let state = |p: [f64; 4]| {
            let mut x = [0.0; 4];
            for (k, &i) in [ix, iy, it, iv].iter().enumerate() {
                x[i] = p[k];
            }
            x
        };
        // θ̇_r at v = 1 for each input alone tells which input steers and gives 1/l.
        let mut probe = |u: [f64; 2]| {
            system.f_ref(&state([0.0, 0.0, 0.3, 1.0]), &u, &mut f);
            f[it]
        };
        let (d0, d1) = (probe([1.0, 0.0]), probe([0.0, 1.0]));
        let (steer, accel, inv_l) = if d0.abs() > 1e-12 { (0, 1, d0) } else { (1, 0, d1) };
        if !(inv_l.is_finite() && inv_l > 0.0) {
            return None;
        }
        let car =
            Self { state: [ix, iy, it, iv], input: [accel, steer], n_inputs: 2, length: 1.0 / inv_l, convention: conv };
        let pts = [
            ([0.0, 0.0, 0.0, 1.0], [0.0, 0.0]),
            ([1.0, -2.0, 0.7, 2.0], [0.5, -0.3]),
            ([-3.0, 4.0, -2.1, 0.6], [-1.0, 0.9]),
            ([0.2, 0.1, 3.0, 2.4], [0.3, 0.2]),
        ];
        for (p, uu) in pts {
            let x = state(p);
            system.f_ref(&x, &uu, &mut f);
            let (a, u) = (uu[accel], uu[steer]);
            let (t, _) = conv.axes(p[2]);
            let mut want = [0.0; 4];
            want[ix] = p[3] * t[0];
            want[iy] = p[3] * t[1];
            want[it] = p[3] * u / car.length;
            want[iv] = a;
            if f.iter().zip(&want).any(|(g, w)| (g - w).abs() > 1e-12 * (1.0 + w.abs())) {
                return None;
            }
        }
        Some(car)
    }

    /// The reference input vector for acceleration `a` and curvature `κ`.
    pub fn inputs(&self, a: f64, kappa: f64) -> Vec<f64> {
        let mut u = vec![0.0; 2];
        u[self.input[0]] = a;
        u[self.input[1]] = kappa * self.length;
        u
    }

    /// The exact solution from `x` under the held input `u` over `h` (see the module doc),
    /// in place.
    #[inline]
    pub fn step(&self, x: &mut [f64], u: &[f64], h: f64) {
        let [ix, iy, it, iv] = self.state;
        let (a, kappa) = (u[self.input[0]], u[self.input[1]] / self.length);
        let v = x[iv];
        let sigma = v * h + 0.5 * a * h * h;
        let phi = kappa * sigma;
        let half = 0.5 * phi;
        let sinc = if half.abs() < 1e-4 { 1.0 - half * half / 6.0 } else { half.sin() / half };
        let (t, _) = self.convention.axes(x[it] + half);
        x[ix] += sigma * sinc * t[0];
        x[iy] += sigma * sinc * t[1];
        x[it] += phi;
        x[iv] = v + a * h;
    }

    /// How far each reference state can leave the chord between two samples `h` apart under a
    /// held input, for references in `region` (over its whole horizon): `M_i h²/8` with `M_i`
    /// a bound on `|ẍ_{r,i}|` — `|a| + v²|u_steer|/l` for `x_r` and `y_r`, `|a||u_steer|/l` for
    /// `θ_r` (the input is held, so `u̇ = 0`), 0 for `v_r` (affine in time). Infinite where the
    /// region leaves a needed variable unbounded. In the reference-state order.
    pub fn chord_margins(&self, system: &System, region: &Region, h: f64) -> Vec<f64> {
        let hull = region.hull();
        let mag = |name: &str| hull.get(name).map_or(f64::INFINITY, |iv| iv.lo.abs().max(iv.hi.abs()));
        let a = mag(&system.reference.inputs[self.input[0]]);
        let u = mag(&system.reference.inputs[self.input[1]]);
        let v = mag(&system.reference.states[self.state[3]]);
        let grow = |m: f64| if m.is_nan() { f64::INFINITY } else { m * h * h / 8.0 };
        let mut out = vec![0.0; 4];
        out[self.state[0]] = grow(a + v * v * u / self.length);
        out[self.state[1]] = grow(a + v * v * u / self.length);
        out[self.state[2]] = grow(a * u / self.length);
        out
    }

    /// Bounds on the reference's speed `|ṗ_r|` and turn rate `|θ̇_r|` over a held-input step
    /// from `x`: the speed is affine in time, so its largest magnitude is at an end.
    #[inline]
    pub fn motion_bound(&self, x: &[f64], u: &[f64], h: f64) -> (f64, f64) {
        let v0 = x[self.state[3]];
        let v1 = v0 + u[self.input[0]] * h;
        let vmax = v0.abs().max(v1.abs());
        (vmax, vmax * (u[self.input[1]] / self.length).abs())
    }

    /// The reference state at pose `[x, y, θ]` and speed `v`.
    pub fn state_at(&self, pose: [f64; 3], v: f64) -> Vec<f64> {
        let mut x = vec![0.0; 4];
        for (k, &i) in self.state[..3].iter().enumerate() {
            x[i] = pose[k];
        }
        x[self.state[3]] = v;
        x
    }

    /// The pose `[x, y, θ]` of a reference state.
    pub fn pose(&self, x: &[f64]) -> [f64; 3] {
        [x[self.state[0]], x[self.state[1]], x[self.state[2]]]
    }
}

/// What a generator's region allows the car: curvature, speed and acceleration bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarLimits {
    /// Largest curvature magnitude, `min(−lo, hi) / l` of the steering input's bounds.
    pub kappa_max: f64,
    /// Speed bounds `[v_lo, v_hi]` (the region's `v_r` bounds).
    pub speed: [f64; 2],
    /// Acceleration bounds `[a_lo, a_hi]`.
    pub accel: [f64; 2],
}

/// Why the car cannot plan in a generator's region, naming the reference variable at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LimitsError {
    /// The region leaves a variable the car's steering needs unbounded.
    #[error("the region does not bound the {role} `{variable}`{}", if *.role == "speed" { "; the car's funnel needs a bounded speed" } else { "" })]
    Unbounded {
        /// What the variable is to the car: `steering input`, `acceleration` or `speed`.
        role: &'static str,
        /// The variable's name in the spec.
        variable: String,
    },
    /// The steering input's bounds do not contain zero strictly inside: the car cannot turn
    /// both ways.
    #[error("the steering input `{variable}` ∈ [{lo}, {hi}] does not allow turning both ways")]
    OneWayTurning {
        /// The steering input's name.
        variable: String,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// The speed may reach zero or below: the planner drives forwards.
    #[error("the speed `{variable}` ∈ [{lo}, {hi}] must stay positive: the planner drives forwards")]
    SpeedNotPositive {
        /// The speed's name.
        variable: String,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
}

impl CarLimits {
    /// The limits of a region (its hull over the horizon).
    pub fn from_region(car: &CarModel, system: &System, region: &Region) -> Result<Self, LimitsError> {
        let hull = region.hull();
        let name = |k: usize, of_inputs: bool| -> &str {
            if of_inputs {
                &system.reference.inputs[k]
            } else {
                &system.reference.states[k]
            }
        };
        let steer = name(car.input[1], true);
        let accel = name(car.input[0], true);
        let speed = name(car.state[3], false);
        let s =
            hull.get(steer).ok_or_else(|| LimitsError::Unbounded { role: "steering input", variable: steer.into() })?;
        let a =
            hull.get(accel).ok_or_else(|| LimitsError::Unbounded { role: "acceleration", variable: accel.into() })?;
        let v = hull.get(speed).ok_or_else(|| LimitsError::Unbounded { role: "speed", variable: speed.into() })?;
        let kappa_max = (-s.lo).min(s.hi) / car.length;
        if kappa_max.is_nan() || kappa_max <= 0.0 {
            return Err(LimitsError::OneWayTurning { variable: steer.into(), lo: s.lo, hi: s.hi });
        }
        if v.lo.is_nan() || v.lo <= 0.0 {
            return Err(LimitsError::SpeedNotPositive { variable: speed.into(), lo: v.lo, hi: v.hi });
        }
        Ok(Self { kappa_max, speed: [v.lo, v.hi], accel: [a.lo, a.hi] })
    }
}

/// The car with each generator's limits: the [`ReferenceModel`] of a kinematic-car reference.
#[derive(Clone, Debug)]
pub struct CarReference {
    /// The car.
    pub car: CarModel,
    /// Each generator's limits, or why the planner cannot steer the car in its region.
    pub limits: Vec<Result<CarLimits, LimitsError>>,
    /// The sharpest curvature each region allows at some clock (`1/l` where it leaves the
    /// steering unbounded), for waypoint legs.
    kappa: Vec<f64>,
    motion: Vec<Motion>,
    regions: Vec<Region>,
    system: System,
}

impl CarReference {
    /// The car with the limits of `generators`' regions.
    pub fn new(car: CarModel, system: &System, generators: &[FunnelGenerator]) -> Result<Self, super::ModelError> {
        let mut limits = Vec::new();
        let mut kappa = Vec::new();
        let mut motion = Vec::new();
        for g in generators {
            let region = RegionIndex::new(g);
            let steer = region.hull_of(&system.reference.inputs[car.input[1]]);
            let k = (-steer.lo).min(steer.hi) / car.length;
            kappa.push(if k.is_finite() { k } else { 1.0 / car.length });
            let v = region.hull_of(&system.reference.states[car.state[3]]);
            let vmax = v.lo.abs().max(v.hi.abs());
            let kmax = steer.lo.abs().max(steer.hi.abs()) / car.length;
            motion.push(Motion { speed: vmax, turn: vmax * kmax, climb: 0.0 });
            limits.push(CarLimits::from_region(&car, system, &g.region));
        }
        let regions = generators.iter().map(|g| g.region.clone()).collect();
        Ok(Self { car, limits, kappa, motion, regions, system: system.clone() })
    }

    /// Generator `g`'s limits, if the car can be steered in its region.
    pub fn limits(&self, g: usize) -> Option<&CarLimits> {
        self.limits[g].as_ref().ok()
    }
}

impl ReferenceModel for CarReference {
    fn kind(&self) -> &'static str {
        "kinematic car"
    }

    fn plane(&self) -> [usize; 2] {
        [self.car.state[0], self.car.state[1]]
    }

    fn heading(&self) -> Option<usize> {
        Some(self.car.state[2])
    }

    #[inline]
    fn direction(&self, x: &[f64]) -> [f64; 2] {
        self.car.convention.axes(x[self.car.state[2]]).0
    }

    fn direction_at(&self, a: f64) -> [f64; 2] {
        self.car.convention.axes(a).0
    }

    fn angle_of(&self, d: [f64; 2]) -> f64 {
        self.car.convention.heading_of(d)
    }

    #[inline]
    fn propagate(&self, x: &mut [f64], u: &[f64], h: f64) {
        self.car.step(x, u, h);
    }

    fn top_motion(&self, g: usize) -> Motion {
        match self.limits(g) {
            Some(l) => {
                let v = l.speed[0].abs().max(l.speed[1].abs());
                Motion { speed: v, turn: v * l.kappa_max, climb: 0.0 }
            }
            None => self.motion[g],
        }
    }

    #[inline]
    fn motion_bound(&self, _g: usize, x: &[f64], u: &[f64], h: f64) -> Motion {
        let (speed, turn) = self.car.motion_bound(x, u, h);
        Motion { speed, turn, climb: 0.0 }
    }

    fn chord_margins(&self, g: usize, h: f64) -> Vec<f64> {
        self.car.chord_margins(&self.system, &self.regions[g], h)
    }

    fn steer(
        &self,
        g: usize,
        from: &[f64],
        target: &Target,
        opts: &SteerOptions,
        _rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Phase>> {
        let lim = self.limits(g)?;
        let [x, y, th] = self.car.pose(from);
        let heading = self.car.convention.heading_of(target.direction);
        let to = [target.position[0], target.position[1], heading];
        let pieces = dubins_pieces(&self.car, [x, y, th], to, lim.kappa_max)?;
        let cruise = opts.cruise_speed.unwrap_or(lim.speed[1]).clamp(lim.speed[0], lim.speed[1]);
        Some(phases_along(&self.car, lim, &pieces, from[self.car.state[3]], cruise, opts.max_len, opts.max_dt))
    }

    fn connect(&self, g: usize, from: &[f64], to: &[f64], max_dt: f64, within: f64) -> Option<Vec<Phase>> {
        let lim = self.limits(g)?;
        let pieces = dubins_pieces(&self.car, self.car.pose(from), self.car.pose(to), lim.kappa_max)?;
        let iv = self.car.state[3];
        let phases = phases_along(&self.car, lim, &pieces, from[iv], to[iv], f64::INFINITY, max_dt);
        let duration: f64 = phases.iter().map(Phase::duration).sum();
        (duration < within).then_some(phases)
    }

    fn pose_connections(
        &self,
        g: usize,
        from: [f64; 3],
        to: [f64; 3],
        speeds: [f64; 2],
        widths: &[f64],
        max_dt: f64,
    ) -> Vec<PoseConnection> {
        let mut out = Vec::new();
        // Words that are the same path (a straight line is LSL, RSR, … with empty turns) are
        // given once.
        let mut tried: Vec<Vec<(f64, f64)>> = Vec::new();
        for &w in widths {
            for pieces in dubins_words(&self.car, from, to, self.kappa[g] / w) {
                let path = drop_empty(&pieces);
                if tried.iter().any(|t| same_path(t, &path)) {
                    continue;
                }
                tried.push(path);
                if let Some(phases) = constant_acceleration(&self.car, &pieces, speeds, max_dt) {
                    out.push(PoseConnection { phases, label: path_label(&pieces, self.car.convention) });
                }
            }
        }
        out
    }

    fn sample_input(&self, g: usize, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        // The acceleration and the curvature the car steers with, in the region's box.
        let (accel, kappa) = match self.limits(g) {
            Some(l) => (l.accel, self.kappa[g]),
            None => ([0.0, 0.0], self.kappa[g]),
        };
        let mut ak = [0.0; 2];
        super::uniform_in(&[accel[0], -kappa], &[accel[1], kappa], rng, &mut ak);
        out.copy_from_slice(&self.car.inputs(ak[0], ak[1]));
    }

    fn steering_refusal(&self, g: usize) -> Option<String> {
        self.limits[g].as_ref().err().map(|e| e.to_string())
    }

    fn pose_state(&self, pose: [f64; 3], speed: f64) -> Option<Vec<f64>> {
        Some(self.car.state_at(pose, speed))
    }

    fn pose_of(&self, x: &[f64]) -> Option<([f64; 3], f64)> {
        Some((self.car.pose(x), x[self.car.state[3]]))
    }
}

/// A pose `[x, y, θ]` in the car's convention as the Dubins library's (from +x,
/// counter-clockwise): the direction `t(θ)` has the angle `atan2(t_y, t_x)`.
fn to_dubins(car: &CarModel, p: [f64; 3]) -> PosRot {
    let (t, _) = car.convention.axes(p[2]);
    PosRot::from_floats(p[0], p[1], t[1].atan2(t[0]))
}

/// The curvature of a Dubins turn in the car's heading convention: a left (counter-clockwise)
/// turn grows the heading when it grows counter-clockwise (`κ = +κ_max`), and shrinks it when it
/// grows clockwise, as the paper's does (`κ = −κ_max`).
fn turn_curvature(car: &CarModel, t: SegmentType, kappa_max: f64) -> f64 {
    let sigma = car.convention.turn.sigma();
    match t {
        SegmentType::L => sigma * kappa_max,
        SegmentType::R => -sigma * kappa_max,
        SegmentType::S => 0.0,
    }
}

/// The curvature-bounded path from pose `from` to pose `to` (`[x, y, θ]`), as `(κ, length)`
/// pieces (`κ` in the car's convention).
pub(crate) fn dubins_pieces(car: &CarModel, from: [f64; 3], to: [f64; 3], kappa_max: f64) -> Option<[(f64, f64); 3]> {
    let path = DubinsPath::shortest_from(to_dubins(car, from), to_dubins(car, to), 1.0 / kappa_max).ok()?;
    pieces_of(car, &path, kappa_max)
}

/// Every Dubins path (the six words LSL … LRL that exist) from `from` to `to` with turns of
/// curvature `kappa`, as `(κ, length)` pieces, shortest first: the alternatives a
/// collision-aware local step tries when the shortest meets an obstacle.
pub(crate) fn dubins_words(car: &CarModel, from: [f64; 3], to: [f64; 3], kappa: f64) -> Vec<[(f64, f64); 3]> {
    let (q0, q1) = (to_dubins(car, from), to_dubins(car, to));
    let mut out: Vec<(f64, [(f64, f64); 3])> = PathType::ALL
        .iter()
        .filter_map(|&w| DubinsPath::new(q0, q1, 1.0 / kappa, w).ok())
        .filter_map(|p| Some((p.length(), pieces_of(car, &p, kappa)?)))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.into_iter().map(|(_, p)| p).collect()
}

fn pieces_of(car: &CarModel, path: &DubinsPath, kappa_max: f64) -> Option<[(f64, f64); 3]> {
    let types = path.path_type.to_segment_types();
    let mut out = [(0.0, 0.0); 3];
    for (i, t) in types.iter().enumerate() {
        out[i] = (turn_curvature(car, *t, kappa_max), path.segment_length(i));
    }
    out.iter().all(|(_, l)| l.is_finite() && *l >= 0.0).then_some(out)
}

/// The pieces of positive length.
fn drop_empty(pieces: &[(f64, f64); 3]) -> Vec<(f64, f64)> {
    pieces.iter().copied().filter(|p| p.1 > 1e-12).collect()
}

/// The same pieces to rounding.
fn same_path(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p.0 - q.0).abs() <= 1e-12 && (p.1 - q.1).abs() <= 1e-9)
}

/// The path as `L`, `S`, `R` pieces (left, straight, right turns in the world) with their
/// lengths, e.g. `R0.70 S0.11 R0.70`; pieces that would print as 0.00 m are left out.
fn path_label(pieces: &[(f64, f64); 3], conv: HeadingConvention) -> String {
    let sigma = conv.turn.sigma();
    pieces
        .iter()
        .filter(|p| p.1 >= 5e-3)
        .map(|&(k, l)| {
            let left = k * sigma > 0.0;
            format!(
                "{}{l:.2}",
                if k == 0.0 {
                    'S'
                } else if left {
                    'L'
                } else {
                    'R'
                }
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The phases that drive `pieces` at the constant acceleration `a = (v₁² − v₀²)/(2L)` from
/// speed `v₀` to `v₁` over the path's length `L`, each piece cut into equal steps of at most
/// `max_dt`; `None` for an empty path or speeds that cannot be driven.
fn constant_acceleration(
    car: &CarModel,
    pieces: &[(f64, f64); 3],
    speeds: [f64; 2],
    max_dt: f64,
) -> Option<Vec<Phase>> {
    let length: f64 = pieces.iter().map(|p| p.1).sum();
    let [v0, v1] = speeds;
    if length.is_nan() || length <= 1e-9 || v0 < 0.0 || v1 < 0.0 || (v0 == 0.0 && v1 == 0.0) {
        return None;
    }
    let a = (v1 * v1 - v0 * v0) / (2.0 * length);
    // Time at arc length s under the constant acceleration a.
    let time_at = |s: f64| if a == 0.0 { s / v0 } else { ((v0 * v0 + 2.0 * a * s).max(0.0).sqrt() - v0) / a };
    let mut phases = Vec::new();
    let mut s0 = 0.0;
    for &(k, len) in pieces {
        if len <= 1e-12 {
            continue;
        }
        let dur = time_at(s0 + len) - time_at(s0);
        s0 += len;
        if !(dur > 0.0 && dur.is_finite()) {
            return None;
        }
        let steps = (dur / max_dt).ceil().max(1.0) as usize;
        phases.push(Phase { input: car.inputs(a, k), dt: dur / steps as f64, steps });
    }
    Some(phases)
}

/// The phases that drive the car from speed `v0` along the pieces `(κ, length)` (cut at arc
/// length `max_len`), ramping the speed towards `v_target` at the acceleration bound and then
/// holding it. Each phase's duration is split into equal steps of at most `max_dt`.
pub(crate) fn phases_along(
    car: &CarModel,
    limits: &CarLimits,
    pieces: &[(f64, f64)],
    v0: f64,
    v_target: f64,
    max_len: f64,
    max_dt: f64,
) -> Vec<Phase> {
    let v_target = v_target.clamp(limits.speed[0], limits.speed[1]);
    let a = if v_target > v0 { limits.accel[1].max(0.0) } else { limits.accel[0].min(0.0) };
    // Arc length of the ramp (infinite if the speed cannot change: no ramp ends).
    let ramp = if a == 0.0 || v_target == v0 { 0.0 } else { (v_target * v_target - v0 * v0) / (2.0 * a) };
    let v_cruise = if a == 0.0 { v0 } else { v_target };
    let time_at = |s: f64| -> f64 {
        if s <= ramp {
            ((v0 * v0 + 2.0 * a * s).max(0.0).sqrt() - v0) / a
        } else {
            let t_ramp = if ramp > 0.0 { (v_cruise - v0) / a } else { 0.0 };
            t_ramp + (s - ramp) / v_cruise
        }
    };
    let mut phases = Vec::new();
    let mut s0 = 0.0;
    for &(kappa, len) in pieces {
        let end = (s0 + len).min(max_len);
        // The ramp's end may fall inside this piece: cut there.
        let mut cuts = vec![s0];
        if ramp > s0 && ramp < end {
            cuts.push(ramp);
        }
        cuts.push(end);
        for w in cuts.windows(2) {
            let (sa, sb) = (w[0], w[1]);
            if sb - sa <= 1e-12 {
                continue;
            }
            let accel = if sb <= ramp + 1e-12 { a } else { 0.0 };
            let dur = time_at(sb) - time_at(sa);
            if !(dur > 0.0 && dur.is_finite()) {
                continue;
            }
            let steps = (dur / max_dt).ceil().max(1.0) as usize;
            phases.push(Phase { input: car.inputs(accel, kappa), dt: dur / steps as f64, steps });
        }
        s0 = end;
        if s0 >= max_len {
            break;
        }
    }
    phases
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bicycle() -> System {
        System::builtin("bicycle").unwrap()
    }

    #[test]
    fn the_bicycle_is_recognised_and_the_pendulum_is_not() {
        let car = CarModel::detect(&bicycle()).unwrap();
        assert_eq!(car.input, [0, 1]);
        assert!((car.length - 0.3).abs() < 1e-12);
        assert!(CarModel::detect(&System::builtin("pendulum").unwrap()).is_none());
    }

    #[test]
    fn the_exact_step_matches_fine_rk4_of_the_reference_model() {
        let sys = bicycle();
        let car = CarModel::detect(&sys).unwrap();
        for (x0, u, h) in [
            ([0.0, -6.0, 0.0, 1.0], [1.0, 0.6], 0.4),
            ([1.0, 2.0, -2.0, 2.5], [-1.0, -0.676], 0.7),
            ([0.0, 0.0, 0.5, 1.5], [0.0, 0.0], 1.0),
            ([0.0, 0.0, 0.5, 1.5], [0.0, 1e-9], 1.0),
        ] {
            let mut exact = x0;
            car.step(&mut exact, &u, h);
            let mut y = x0.to_vec();
            let n = 4000;
            let dt = h / n as f64;
            let mut f = [[0.0; 4]; 4];
            for _ in 0..n {
                let mut tmp = [0.0; 4];
                sys.f_ref(&y, &u, &mut f[0]);
                for i in 0..4 {
                    tmp[i] = y[i] + 0.5 * dt * f[0][i];
                }
                sys.f_ref(&tmp, &u, &mut f[1]);
                for i in 0..4 {
                    tmp[i] = y[i] + 0.5 * dt * f[1][i];
                }
                sys.f_ref(&tmp, &u, &mut f[2]);
                for i in 0..4 {
                    tmp[i] = y[i] + dt * f[2][i];
                }
                sys.f_ref(&tmp, &u, &mut f[3]);
                for i in 0..4 {
                    y[i] += dt / 6.0 * (f[0][i] + 2.0 * f[1][i] + 2.0 * f[2][i] + f[3][i]);
                }
            }
            for i in 0..4 {
                assert!((exact[i] - y[i]).abs() < 1e-10, "{x0:?} {u:?}: {exact:?} vs {y:?}");
            }
        }
    }

    #[test]
    fn phases_follow_the_dubins_path_to_its_end_pose() {
        let sys = bicycle();
        let car = CarModel::detect(&sys).unwrap();
        let limits = CarLimits { kappa_max: 0.676 / 0.3, speed: [0.5, 2.5], accel: [-1.0, 1.0] };
        for (from, to) in [
            ([0.0, -6.0, 0.0], [2.0, -3.0, 1.5]),
            ([0.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::PI]),
            ([1.0, 1.0, 2.0], [-3.0, 4.0, -1.0]),
        ] {
            let pieces = dubins_pieces(&car, from, to, limits.kappa_max).unwrap();
            let phases = phases_along(&car, &limits, &pieces, 1.0, 2.5, f64::INFINITY, 0.05);
            let mut x = [from[0], from[1], from[2], 1.0];
            for p in &phases {
                assert!(p.dt <= 0.05 + 1e-12);
                assert!(p.input[1].abs() <= 0.676 + 1e-12 && p.input[0].abs() <= 1.0);
                for _ in 0..p.steps {
                    car.step(&mut x, &p.input, p.dt);
                    assert!(x[3] >= 1.0 - 1e-9 && x[3] <= 2.5 + 1e-9, "speed {}", x[3]);
                }
            }
            let dth = funnel_core::system::wrap_angle(x[2] - to[2]);
            assert!((x[0] - to[0]).abs() < 1e-8 && (x[1] - to[1]).abs() < 1e-8 && dth.abs() < 1e-8, "{x:?} vs {to:?}");
        }
    }
}
