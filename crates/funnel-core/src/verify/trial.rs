//! One trial: [`TrialPlan`] holds what every trial shares (the system, the region mapped onto
//! the reference's indices, the options); for a trial index it draws an admissible reference
//! (by rejection, with corners and steering where random inputs get trapped), starts the error
//! on the funnel boundary, simulates the true closed loop and scores it ([`TrialOutcome`]). A
//! file of its own: how a trial is drawn and simulated changes apart from the options, the
//! report and the scheduling of the trials.

use super::options::VerifyOptions;
use super::report::Escape;
use super::sample::{boundary_point, corners, gaussian, DisturbanceSchedule};
use crate::error::{CoreError, Result};
use crate::generator::{FunnelEvaluator, FunnelGenerator};
use crate::region::Region;
use crate::simulate::{rk4_step, simulate_closed_loop, Integrator, OdeSystem, ReferenceInputs, Workspace};
use crate::system::System;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub(super) struct TrialOutcome {
    pub(super) max_level: f64,
    pub(super) truncated: bool,
    pub(super) clipped: u64,
    pub(super) left_funnel: bool,
    pub(super) left_tracking: bool,
    pub(super) escape: Option<Escape>,
}

/// What every trial shares: the system, the region mapped onto reference indices, options.
pub(super) struct TrialPlan<'a> {
    system: &'a System,
    region: &'a Region,
    /// For each reference state: its index in the region, if restricted.
    state_bound: Vec<Option<usize>>,
    /// For each reference input: its index in the region.
    input_bound: Vec<usize>,
    tracking: Vec<Option<(f64, f64)>>,
    horizon: Option<f64>,
    pub(super) duration: f64,
    opts: &'a VerifyOptions,
}

impl<'a> TrialPlan<'a> {
    pub(super) fn new(g: &'a FunnelGenerator, system: &'a System, opts: &'a VerifyOptions) -> Result<Self> {
        if system.states != g.state_vars || system.inputs != g.input_vars || system.reference.states != g.ref_state_vars
        {
            return Err(CoreError::Generator(format!(
                "the generator is for states {:?}, inputs {:?}, reference states {:?}; the system `{}` has {:?}, {:?}, {:?}",
                g.state_vars, g.input_vars, g.ref_state_vars, system.name, system.states, system.inputs, system.reference.states
            )));
        }
        if system.error_map != g.error {
            return Err(CoreError::Generator(format!(
                "the generator uses the `{}` error map, the system `{}` the `{}` one",
                g.error.as_str(),
                system.name,
                system.error_map.as_str()
            )));
        }
        opts.check(opts.run_duration(g))?;
        let names: Vec<&str> = g.region.names().collect();
        let state_bound = g.ref_state_vars.iter().map(|v| names.iter().position(|n| n == v)).collect();
        let input_bound = g
            .ref_input_vars
            .iter()
            .map(|v| names.iter().position(|n| n == v).expect("validated: every reference input is bounded"))
            .collect();
        let tracking = g.tracking_bounds.iter().map(|b| b.map(|i| (i.lo, i.hi))).collect();
        Ok(Self {
            system,
            region: &g.region,
            state_bound,
            input_bound,
            tracking,
            horizon: g.horizon,
            duration: opts.run_duration(g),
            opts,
        })
    }

    /// True if the reference state is inside the region's state bounds at `t`, up to rounding
    /// (`1e-9` relative): a bound that pinches to a point (a stopping task's `v_r(T) = 0`) is
    /// met by the steered continuation to rounding, never exactly.
    fn state_ok(&self, t: f64, xr: &[f64]) -> bool {
        self.state_bound.iter().zip(xr).all(|(b, &x)| {
            b.is_none_or(|k| {
                let (lo, hi) = self.region.bounds_at(k, t);
                let tol = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
                lo - tol <= x && x <= hi + tol
            })
        })
    }

    /// The reference steered towards the input `target`: at every step the input starts at
    /// `target` (clipped to the step's input box) and, for each bounded state whose one-step
    /// prediction would leave its bound, the input that drives that state most is moved just
    /// enough to land on the bound (still clipped). Returns the per-step inputs and the end
    /// state if the reference stays inside.
    ///
    /// Constant inputs cannot follow a region that pinches (`v_r ∈ [1, 2](1 − t)` with
    /// `v̇_r = u_r1`: only `u_r1 = −v_r(0)` exactly stays inside); this feedback does, since the
    /// one-step reachable set of such a chain always meets the next step's bounds.
    fn steered_segment(&self, t0: f64, xr: &[f64], target: &[f64], dur: f64) -> Option<(Vec<InputPiece>, Vec<f64>)> {
        let (n, m) = (xr.len(), target.len());
        let steps = (dur / self.opts.dt).ceil().max(1.0) as usize;
        let h = dur / steps as f64;
        let mut y = xr.to_vec();
        let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
        let mut ws = Workspace::new(n);
        // A constant input per step: the signal leaves `model.u` as set.
        let mut model = RefModel { system: self.system, input: |_: f64, _: &mut [f64]| {}, u: vec![0.0; m] };
        let mut out = Vec::with_capacity(steps);
        for s in 0..steps {
            let t = t0 + s as f64 * h;
            let bx = self.input_box(t, t + h)?;
            let mut u: Vec<f64> = target.iter().zip(&bx).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect();
            for (i, b) in self.state_bound.iter().enumerate() {
                let Some(k) = *b else { continue };
                self.system.f_ref(&y, &u, &mut f0);
                let (lo, hi) = self.region.bounds_at(k, t + h);
                let pred = y[i] + h * f0[i];
                if lo <= pred && pred <= hi {
                    continue;
                }
                // The input with the largest effect on ẋ_i (the reference models are affine
                // in their inputs, so one difference quotient is exact).
                let mut best = None;
                for j in 0..m {
                    let mut up = u.clone();
                    up[j] += 1.0;
                    self.system.f_ref(&y, &up, &mut f1);
                    let sens = f1[i] - f0[i];
                    if sens.abs() > 1e-12 && best.is_none_or(|(_, s): (usize, f64)| sens.abs() > s.abs()) {
                        best = Some((j, sens));
                    }
                }
                let Some((j, sens)) = best else { continue };
                let goal = if pred < lo { lo } else { hi };
                u[j] = (u[j] + (goal - pred) / (h * sens)).clamp(bx[j].0, bx[j].1);
            }
            model.u.copy_from_slice(&u);
            rk4_step(&mut model, t, &mut y, h, &mut ws);
            if !self.state_ok(t + h, &y) {
                return None;
            }
            out.push((h, u));
        }
        Some((out, y))
    }

    /// The box of admissible constant reference inputs over `[t0, t1]`: the intersection of
    /// the bounds over the interval (rigorous enclosure of each bound's range). Bounds that
    /// touch (an intersection empty only by the enclosure's outward rounding) give a point.
    fn input_box(&self, t0: f64, t1: f64) -> Option<Vec<(f64, f64)>> {
        let span = crate::interval::Interval::new(t0, t1);
        self.input_bound
            .iter()
            .map(|&k| {
                let b = &self.region.bounds()[k];
                let lo = b.lower.range(span).hi;
                let hi = b.upper.range(span).lo;
                if lo <= hi {
                    Some((lo, hi))
                } else if lo - hi <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
                    let m = 0.5 * (lo + hi);
                    Some((m, m))
                } else {
                    None
                }
            })
            .collect()
    }

    /// `u_r(t) = lo(t) + α∘(hi(t) − lo(t))`: a constant fraction `α ∈ [0, 1]^m` of the input
    /// bounds, admissible at every time even when the bounds vary.
    fn fraction_input(&self, t: f64, alpha: &[f64], u: &mut [f64]) {
        for ((ui, &k), a) in u.iter_mut().zip(&self.input_bound).zip(alpha) {
            let (lo, hi) = self.region.bounds_at(k, t);
            *ui = lo + a * (hi - lo);
        }
    }

    /// Integrates the reference model from `(t0, xr)` for `dur` under the input `input(t, u)`,
    /// returning the end state if it stays in the region throughout.
    fn ref_segment(&self, t0: f64, xr: &[f64], input: impl Fn(f64, &mut [f64]), dur: f64) -> Option<Vec<f64>> {
        let steps = (dur / self.opts.dt).ceil().max(1.0) as usize;
        let h = dur / steps as f64;
        let mut y = xr.to_vec();
        let mut ws = Workspace::new(y.len());
        let mut model = RefModel { system: self.system, input, u: vec![0.0; self.input_bound.len()] };
        for s in 0..steps {
            let t = t0 + s as f64 * h;
            rk4_step(&mut model, t, &mut y, h, &mut ws);
            if !self.state_ok(t + h, &y) {
                return None;
            }
        }
        Some(y)
    }

    fn candidate(&self, rng: &mut ChaCha8Rng, bx: &[(f64, f64)], bang: bool) -> Vec<f64> {
        bx.iter()
            .map(|&(lo, hi)| {
                if bang {
                    if rng.gen_bool(0.5) {
                        hi
                    } else {
                        lo
                    }
                } else {
                    rng.gen_range(lo..=hi)
                }
            })
            .collect()
    }

    /// True if some continuation keeps the reference inside for the look-ahead window: a
    /// constant fraction of the input bounds (the middle, corners, random points).
    fn viable(&self, rng: &mut ChaCha8Rng, t: f64, xr: &[f64]) -> bool {
        let end = match self.horizon {
            Some(h) => (t + self.opts.lookahead).min(h),
            None => t + self.opts.lookahead,
        };
        if end <= t {
            return true;
        }
        let m = self.input_bound.len();
        let unit = vec![(0.0, 1.0); m];
        let mut tries = vec![vec![0.5; m]];
        for _ in 0..6 {
            tries.push(self.candidate(rng, &unit, true));
            tries.push(self.candidate(rng, &unit, false));
        }
        let constant = |a: &Vec<f64>| self.ref_segment(t, xr, |tt, u| self.fraction_input(tt, a, u), end - t).is_some();
        if tries.iter().any(constant) {
            return true;
        }
        // Steered towards the middle of the input box (a pinching region).
        if let Some(bx) = self.input_box(t, end) {
            let mid: Vec<f64> = bx.iter().map(|(l, h)| 0.5 * (l + h)).collect();
            if self.steered_segment(t, xr, &mid, end - t).is_some() {
                return true;
            }
        }
        // Brake, then reverse: two bang-bang pieces, switching at a random time of the window.
        (0..8).any(|_| {
            let (a, b) = (self.candidate(rng, &unit, true), self.candidate(rng, &unit, true));
            let switch = t + rng.gen_range(0.1..0.9) * (end - t);
            self.ref_segment(t, xr, |tt, u| self.fraction_input(tt, if tt < switch { &a } else { &b }, u), end - t)
                .is_some()
        })
    }

    /// A random admissible reference: initial state and piecewise-constant inputs.
    pub(super) fn reference(&self, rng: &mut ChaCha8Rng) -> Result<(Vec<f64>, ReferenceInputs, bool)> {
        let n = self.state_bound.len();
        let mut xr0 = vec![0.0; n];
        let mut found = false;
        for _ in 0..200 {
            for (i, b) in self.state_bound.iter().enumerate() {
                xr0[i] = match b {
                    Some(k) => {
                        let (lo, hi) = self.region.bounds_at(*k, 0.0);
                        rng.gen_range(lo..=hi)
                    }
                    None => rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
                };
            }
            if self.viable(rng, 0.0, &xr0) {
                found = true;
                break;
            }
        }
        if !found {
            return Err(CoreError::Domain(
                "no admissible reference start found: the region admits no reference that stays inside for the look-ahead window"
                    .into(),
            ));
        }
        let bang_style = rng.gen_bool(0.5);
        let mut segments: Vec<(f64, Vec<f64>)> = Vec::new();
        let (mut t, mut xr) = (0.0, xr0.clone());
        let mut truncated = false;
        while t < self.duration - 1e-12 {
            let dur = rng.gen_range(self.opts.segment.0..=self.opts.segment.1).min(self.duration - t);
            let Some(bx) = self.input_box(t, t + dur) else {
                truncated = true;
                break;
            };
            let mut accepted = None;
            let mut fallback = None;
            for attempt in 0..24 {
                let u = self.candidate(rng, &bx, bang_style && attempt < 12);
                if let Some(end) = self.ref_segment(t, &xr, |_, v| v.copy_from_slice(&u), dur) {
                    if self.viable(rng, t + dur, &end) {
                        accepted = Some((dur, u, end));
                        break;
                    }
                    fallback.get_or_insert((dur, u, end));
                }
            }
            // A viable state near the edge of the viability kernel may need full braking, which
            // random inputs never hit exactly: try every corner of the input box, on shorter
            // and shorter segments, before accepting an end state with no witness.
            let mut short = dur;
            while accepted.is_none() && short >= self.opts.dt {
                let Some(bx) = self.input_box(t, t + short) else { break };
                accepted = corners(&bx).into_iter().find_map(|u| {
                    let end = self.ref_segment(t, &xr, |_, v| v.copy_from_slice(&u), short)?;
                    self.viable(rng, t + short, &end).then_some((short, u, end))
                });
                short *= 0.5;
            }
            if let Some((d, u, end)) = accepted {
                segments.push((d, u));
                xr = end;
                t += d;
                continue;
            }
            // Steer towards a random target input (a pinching region admits no constant one).
            let target = self.candidate(rng, &bx, bang_style);
            if let Some((steps, end)) =
                self.steered_segment(t, &xr, &target, dur).filter(|(_, e)| self.viable(rng, t + dur, e))
            {
                segments.extend(steps);
                xr = end;
                t += dur;
                continue;
            }
            match fallback {
                Some((d, u, end)) => {
                    segments.push((d, u));
                    xr = end;
                    t += d;
                }
                None => {
                    truncated = true;
                    break;
                }
            }
        }
        if segments.is_empty() {
            // Nothing could be generated: check the start alone over one short step.
            let bx = self.input_box(0.0, self.opts.dt).unwrap_or_default();
            segments.push((self.opts.dt, bx.iter().map(|(l, h)| 0.5 * (l + h)).collect()));
        }
        Ok((xr0, ReferenceInputs::new(segments)?, truncated))
    }

    pub(super) fn run(&self, ev: &FunnelEvaluator, trial: u64) -> Result<TrialOutcome> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.opts.seed);
        rng.set_stream(trial);
        let (xr0, reference, truncated) = self.reference(&mut rng)?;
        let sys = self.system;
        let (n, ne) = (sys.n_states(), ev.num_errors());
        // Initial error on the funnel boundary along a random direction.
        let dir: Vec<f64> = (0..ne).map(|_| gaussian(&mut rng)).collect();
        let e0 = boundary_point(ev, &xr0, &dir)?;
        let mut x0 = vec![0.0; n];
        sys.state_from_error(&e0, &xr0, &mut x0);
        // Disturbance schedule.
        let dist = DisturbanceSchedule::random(&mut rng, &sys.disturbance_bounds, self.duration, self.opts.segment);
        let mut e_buf = vec![0.0; ne];
        let mut feedback = |t: f64, x: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]| {
            sys.error(x, xr, &mut e_buf);
            // Dimensions were validated with the generator; an error here cannot occur.
            let _ = ev.feedback(t, &e_buf, xr, ur, u);
        };
        let mut disturbance = |t: f64, _x: &[f64], d: &mut [f64]| dist.at(t, d);
        let traj = simulate_closed_loop(
            sys,
            &x0,
            &xr0,
            &reference,
            &mut feedback,
            &mut disturbance,
            Integrator::Rk4 { dt: self.opts.dt },
        )?;
        let mut out = TrialOutcome {
            max_level: 0.0,
            truncated,
            clipped: 0,
            left_funnel: false,
            left_tracking: false,
            escape: None,
        };
        let mut e = vec![0.0; ne];
        let mut u_raw = vec![0.0; sys.n_inputs()];
        let beta = ev.beta();
        for k in 0..traj.len() {
            let t = traj.times[k];
            let (x, xr, ur) = (traj.state(k), traj.ref_state(k), traj.ref_input(k));
            sys.error(x, xr, &mut e);
            let level = ev.value(t, &e, xr)? / beta;
            out.max_level = out.max_level.max(level);
            ev.feedback(t, &e, xr, ur, &mut u_raw)?;
            if u_raw.iter().zip(&sys.input_bounds).any(|(u, b)| !b.contains(*u)) {
                out.clipped += 1;
            }
            let left_funnel = level > 1.0 + self.opts.level_tol;
            let left_tracking =
                self.tracking.iter().zip(&e).any(|(b, &ei)| b.is_some_and(|(lo, hi)| ei < lo - 1e-9 || ei > hi + 1e-9));
            out.left_funnel |= left_funnel;
            out.left_tracking |= left_tracking;
            if (left_funnel || left_tracking) && out.escape.is_none() {
                out.escape = Some(Escape { trial, t, level, error: e.clone(), ref_state: xr.to_vec(), left_funnel });
            }
        }
        Ok(out)
    }
}

/// The reference model under an input signal `input(t, u_r)`, as an ODE for the integrators.
struct RefModel<'a, F: Fn(f64, &mut [f64])> {
    system: &'a System,
    input: F,
    u: Vec<f64>,
}

impl<F: Fn(f64, &mut [f64])> OdeSystem for RefModel<'_, F> {
    fn dim(&self) -> usize {
        self.system.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.input)(t, &mut self.u);
        self.system.f_ref(y, &self.u, dy);
    }
}

/// A piece of a piecewise-constant reference input: `(duration, u_r)`.
type InputPiece = (f64, Vec<f64>);
