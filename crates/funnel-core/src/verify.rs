//! The Monte Carlo check of a funnel generator, independent of the SOS proof.
//!
//! Each trial simulates the **true** system — exact `sin`/`cos`, inputs clipped to `U` — in
//! closed loop with `u = K̂(t, e, x_r, u_r)`, tracking an admissible reference, and counts an
//! escape when the state leaves the funnel (`V̂(t, e, x_r) > β(1 + level_tol)`) or the error
//! leaves the tracking box `E`. Trials start *on* the funnel boundary, where the decrease
//! condition `dV̂/dt < 0` is tight, so a wrong `V̂` or `K̂` shows quickly.
//!
//! * **References** are piecewise constant in the reference inputs, chosen by rejection so that
//!   the reference stays in `R^s(t)`: a candidate segment (a random point of the input box, or a
//!   bang-bang corner) is accepted if the reference stays inside over the segment and some
//!   constant continuation keeps it inside for a look-ahead window afterwards (a witness that
//!   the end state is viable — a double integrator at full speed near its bound cannot stop in
//!   time). Time-varying input bounds are respected over the whole segment (the input is drawn
//!   from the intersection of the bounds over the segment). Unrestricted reference states
//!   start uniformly in `[−π, π]`.
//! * **Disturbances**, per trial: a constant vertex of `D` (worst case), bang-bang switching
//!   between vertices at random times, or random piecewise-constant values in `D`.
//! * Trials are independent and deterministic given `(seed, trial index)`, whatever the number
//!   of threads.
//!
//! **Bounded work.** [`VerifyOptions::check`] refuses, before anything runs: no trials; a run
//! shorter than one step `dt` or not finite; a run of more than [`MAX_RUN_STEPS`] steps (each
//! run keeps its trajectory, `8·(1 + 2n + m + m_r + n_d)` bytes per step); and a check of more
//! than [`MAX_TOTAL_STEPS`] RK4 steps in all (`trials × ⌈duration/dt⌉`).

use crate::error::{CoreError, Result};
use crate::generator::{FunnelEvaluator, FunnelGenerator, MonteCarloResult};
use crate::region::Region;
use crate::simulate::{rk4_step, simulate_closed_loop, Integrator, OdeSystem, ReferenceInputs, Workspace};
use crate::system::System;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Most RK4 steps one run may take, `⌈duration/dt⌉ ≤ 10⁶` (2000 s at the default
/// `dt = 2·10⁻³`): a run keeps its whole trajectory in memory, about 100 MB per worker thread
/// at this length for the vehicle.
pub const MAX_RUN_STEPS: f64 = 1e6;

/// Most RK4 steps one check may take in all, `trials × ⌈duration/dt⌉ ≤ 10¹⁰`: at the measured
/// few microseconds per step of the vehicle's closed loop, several hours on a laptop. (The
/// default check, 10 000 runs of 3 s, is 1.5·10⁷ steps.)
pub const MAX_TOTAL_STEPS: f64 = 1e10;

/// Options of [`verify`].
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// Number of closed-loop runs.
    pub trials: u64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Length of a run in seconds for a time-invariant generator (a time-varying one runs its
    /// whole horizon).
    pub duration: f64,
    /// RK4 step in seconds.
    pub dt: f64,
    /// Range of reference segment durations in seconds.
    pub segment: (f64, f64),
    /// Look-ahead window of the reference viability check, seconds.
    pub lookahead: f64,
    /// Relative tolerance on the level: an escape is `V̂ > β(1 + level_tol)`. RK4 at the default
    /// step is accurate to far below it, so it only absorbs rounding at the starting boundary.
    pub level_tol: f64,
    /// Worker threads (0: all available cores).
    pub threads: usize,
    /// When given, incremented once per finished run, for a progress display that reads it
    /// from another thread.
    pub progress: Option<Arc<AtomicU64>>,
    /// When given and raised, the runs stop before their next trial and [`verify`] returns
    /// [`CoreError::Interrupted`].
    pub cancel: Option<crate::cancel::CancelFlag>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        Self {
            trials: 1000,
            seed: 1,
            duration: 3.0,
            dt: 2e-3,
            segment: (0.1, 0.6),
            lookahead: 2.0,
            level_tol: 1e-6,
            threads: 0,
            progress: None,
            cancel: None,
        }
    }
}

impl VerifyOptions {
    /// The length of every run for `generator`: its horizon if it is time-varying, else
    /// [`VerifyOptions::duration`].
    pub fn run_duration(&self, generator: &FunnelGenerator) -> f64 {
        generator.horizon.unwrap_or(self.duration)
    }

    /// RK4 steps of one run of `duration` seconds, `⌈duration/dt⌉`.
    pub fn steps_per_run(&self, duration: f64) -> f64 {
        (duration / self.dt).ceil().max(1.0)
    }

    /// Refuses options that are nonsense or would run past the documented limits, for runs of
    /// `duration` seconds (see the module doc): `trials ≥ 1`; `duration` finite and at least
    /// one step `dt`; at most [`MAX_RUN_STEPS`] steps per run and [`MAX_TOTAL_STEPS`] in all;
    /// `dt`, the segment range, the look-ahead and `level_tol` positive and finite. The
    /// messages name the option (`trials`, `duration`, …) and the limit.
    pub fn check(&self, duration: f64) -> Result<()> {
        let bad = |m: String| Err(CoreError::Domain(m));
        if self.trials == 0 {
            return bad("trials = 0: the check needs at least one run".into());
        }
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !ok(self.dt) {
            return bad(format!("dt = {}: the step must be a positive number of seconds", self.dt));
        }
        if !(ok(self.segment.0) && self.segment.1.is_finite() && self.segment.0 <= self.segment.1) {
            return bad(format!("segment = {:?}: expected 0 < shortest ≤ longest, finite", self.segment));
        }
        if !ok(self.lookahead) {
            return bad(format!("lookahead = {}: must be a positive number of seconds", self.lookahead));
        }
        if !(self.level_tol.is_finite() && self.level_tol >= 0.0) {
            return bad(format!("level_tol = {}: must be a finite number ≥ 0", self.level_tol));
        }
        if !duration.is_finite() {
            return bad(format!("duration = {duration}: a run must last a finite number of seconds"));
        }
        if duration < self.dt {
            return bad(format!(
                "duration = {duration} s is shorter than one integration step (dt = {} s): nothing would be checked",
                self.dt
            ));
        }
        let per_run = self.steps_per_run(duration);
        if per_run > MAX_RUN_STEPS {
            return bad(format!(
                "duration = {duration} s is {per_run:.3e} steps of dt = {} s per run, beyond the limit of {MAX_RUN_STEPS:.0e} \
                 steps ({} s): every run keeps its trajectory in memory; check shorter runs",
                self.dt,
                MAX_RUN_STEPS * self.dt
            ));
        }
        let total = per_run * self.trials as f64;
        if total > MAX_TOTAL_STEPS {
            return bad(format!(
                "trials = {} × duration = {duration} s is {total:.3e} RK4 steps (dt = {} s), beyond the limit of \
                 {MAX_TOTAL_STEPS:.0e} steps (hours of work): lower trials or duration",
                self.trials, self.dt
            ));
        }
        Ok(())
    }
}

/// Where and how a run first left the funnel or the tracking box.
#[derive(Clone, Debug, PartialEq)]
pub struct Escape {
    /// Trial index.
    pub trial: u64,
    /// Time of the escape.
    pub t: f64,
    /// `V̂/β` at that time.
    pub level: f64,
    /// The error at that time.
    pub error: Vec<f64>,
    /// The reference state at that time.
    pub ref_state: Vec<f64>,
    /// True if it left the funnel, false if only the tracking box.
    pub left_funnel: bool,
}

/// The outcome of [`verify`].
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyReport {
    /// The counts written into the generator's certificate.
    pub result: MonteCarloResult,
    /// Runs whose reference could not be extended inside the region for the whole duration
    /// (they are checked over the part that was generated).
    pub truncated_references: u64,
    /// Samples at which the feedback exceeded the input limits (clipping acted).
    pub clipped_samples: u64,
    /// The first escape, by trial index, if any.
    pub first_escape: Option<Escape>,
    /// Wall-clock time in seconds.
    pub seconds: f64,
}

impl VerifyReport {
    /// True if no run escaped.
    pub fn passed(&self) -> bool {
        self.result.funnel_escapes == 0 && self.result.tracking_escapes == 0
    }
}

/// Runs the Monte Carlo check of `generator` on `system` (the system it was computed for).
pub fn verify(generator: &FunnelGenerator, system: &System, opts: &VerifyOptions) -> Result<VerifyReport> {
    let ev = generator.evaluator()?;
    let plan = TrialPlan::new(generator, system, opts)?;
    let progress = opts.progress.as_deref();
    let start = std::time::Instant::now();
    let threads = match opts.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .max(1);
    let outcomes: Vec<Result<Vec<TrialOutcome>>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads as u64)
            .map(|w| {
                let (plan, ev) = (&plan, &ev);
                s.spawn(move || {
                    (w..opts.trials)
                        .step_by(threads)
                        .map(|i| {
                            if opts.cancel.as_ref().is_some_and(|c| c.is_cancelled()) {
                                return Err(CoreError::Interrupted);
                            }
                            let r = plan.run(ev, i);
                            if let Some(c) = progress {
                                c.fetch_add(1, Ordering::Relaxed);
                            }
                            r
                        })
                        .collect::<Result<Vec<_>>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(CoreError::Domain("a verification worker panicked".into()))))
            .collect()
    });
    let mut report = VerifyReport {
        result: MonteCarloResult {
            trials: opts.trials,
            funnel_escapes: 0,
            tracking_escapes: 0,
            seed: opts.seed,
            max_level: 0.0,
            duration: Some(plan.duration),
            extra: Default::default(),
        },
        truncated_references: 0,
        clipped_samples: 0,
        first_escape: None,
        seconds: 0.0,
    };
    for o in outcomes {
        for t in o? {
            report.result.max_level = report.result.max_level.max(t.max_level);
            report.truncated_references += t.truncated as u64;
            report.clipped_samples += t.clipped;
            report.result.funnel_escapes += t.left_funnel as u64;
            report.result.tracking_escapes += t.left_tracking as u64;
            if let Some(esc) = t.escape {
                if report.first_escape.as_ref().is_none_or(|f| esc.trial < f.trial) {
                    report.first_escape = Some(esc);
                }
            }
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// [`verify`], then writes the result into the generator's certificate.
pub fn verify_and_record(
    generator: &mut FunnelGenerator,
    system: &System,
    opts: &VerifyOptions,
) -> Result<VerifyReport> {
    let report = verify(generator, system, opts)?;
    generator.certificate.monte_carlo = Some(report.result.clone());
    Ok(report)
}

struct TrialOutcome {
    max_level: f64,
    truncated: bool,
    clipped: u64,
    left_funnel: bool,
    left_tracking: bool,
    escape: Option<Escape>,
}

/// What every trial shares: the system, the region mapped onto reference indices, options.
struct TrialPlan<'a> {
    system: &'a System,
    region: &'a Region,
    /// For each reference state: its index in the region, if restricted.
    state_bound: Vec<Option<usize>>,
    /// For each reference input: its index in the region.
    input_bound: Vec<usize>,
    tracking: Vec<Option<(f64, f64)>>,
    horizon: Option<f64>,
    duration: f64,
    opts: &'a VerifyOptions,
}

impl<'a> TrialPlan<'a> {
    fn new(g: &'a FunnelGenerator, system: &'a System, opts: &'a VerifyOptions) -> Result<Self> {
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
    fn reference(&self, rng: &mut ChaCha8Rng) -> Result<(Vec<f64>, ReferenceInputs, bool)> {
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

    fn run(&self, ev: &FunnelEvaluator, trial: u64) -> Result<TrialOutcome> {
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

/// The corners of a box (`2^m` of them; the boxes here have one or two inputs).
fn corners(bx: &[(f64, f64)]) -> Vec<Vec<f64>> {
    (0..1usize << bx.len().min(10))
        .map(|mask| bx.iter().enumerate().map(|(i, &(lo, hi))| if mask >> i & 1 == 1 { hi } else { lo }).collect())
        .collect()
}

/// A standard normal sample (Box–Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The point `s·dir` with `V̂(0, s·dir, x_r) = β` (just inside), by doubling then bisection.
/// The funnel is star-shaped about `e = 0` along the ray in the cases that matter; if `V̂`
/// exceeds `β` already at `e = 0` (condition 1 violated) the trial starts at `e = 0`, which
/// then counts as an escape.
pub fn boundary_point(ev: &FunnelEvaluator, xr: &[f64], dir: &[f64]) -> Result<Vec<f64>> {
    let beta = ev.beta();
    let at = |s: f64| -> Result<f64> {
        let e: Vec<f64> = dir.iter().map(|d| s * d).collect();
        ev.value(0.0, &e, xr)
    };
    if at(0.0)? > beta {
        return Ok(vec![0.0; dir.len()]);
    }
    let mut hi = 1e-3;
    while at(hi)? <= beta {
        hi *= 2.0;
        if hi > 1e6 {
            return Err(CoreError::Generator(
                "the funnel is unbounded along a direction; V̂ is not radially unbounded".into(),
            ));
        }
    }
    let mut lo = 0.0;
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if at(m)? <= beta {
            lo = m;
        } else {
            hi = m;
        }
    }
    Ok(dir.iter().map(|d| lo * d).collect())
}

/// A disturbance signal chosen per trial: constant at a vertex of `D`, bang-bang between
/// vertices, or random piecewise-constant inside `D`.
#[derive(Clone, Debug)]
pub struct DisturbanceSchedule {
    /// `(start time, value)` in increasing time.
    pieces: Vec<(f64, Vec<f64>)>,
}

impl DisturbanceSchedule {
    /// A schedule over `[0, duration]` with pieces of random length in `seg` (one of the three
    /// kinds, chosen at random).
    pub fn random(rng: &mut ChaCha8Rng, bounds: &[crate::interval::Interval], duration: f64, seg: (f64, f64)) -> Self {
        let vertex = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            bounds.iter().map(|b| if rng.gen_bool(0.5) { b.hi } else { b.lo }).collect()
        };
        let mode = rng.gen_range(0..3);
        let mut pieces = vec![(0.0, vertex(rng))];
        if mode > 0 {
            let mut t = 0.0;
            while t < duration {
                t += rng.gen_range(seg.0..=seg.1);
                let v =
                    if mode == 1 { vertex(rng) } else { bounds.iter().map(|b| rng.gen_range(b.lo..=b.hi)).collect() };
                pieces.push((t, v));
            }
        }
        Self { pieces }
    }

    /// The disturbance `d(t)`.
    pub fn at(&self, t: f64, d: &mut [f64]) {
        let k = self.pieces.partition_point(|(s, _)| *s <= t).saturating_sub(1);
        d.copy_from_slice(&self.pieces[k].1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::{Certificate, SystemRef, GENERATOR_FORMAT};
    use crate::interval::{Interval, NamedBox};
    use crate::polynomial::Polynomial;
    use crate::spec::ErrorMapKind;

    /// The double integrator with the LQR funnel (Q = I, R = 1): `P = [[√3, 1], [1, √3]]`,
    /// `K = [1, √3]`. The error dynamics are exactly `ė = (A − BK)e`, so `V̇ = −eᵀ(Q + KᵀK)e < 0`
    /// everywhere; the input `u_r − Ke` stays in `|u| ≤ 1` for `|u_r| ≤ 0.5` when
    /// `max_{V ≤ β} |Ke| = √(β·KP⁻¹Kᵀ) = √(√3 β) ≤ 0.5`, i.e. `β ≤ 0.1443`. A certificate by
    /// hand, so the check must see no escape.
    fn lqr_generator(v: Polynomial, beta: f64) -> FunnelGenerator {
        let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
        let k = &(&Polynomial::var("u_r") - &e0) - &(3f64.sqrt() * &e1);
        FunnelGenerator {
            format: GENERATOR_FORMAT.into(),
            name: "di-lqr".into(),
            system: SystemRef { name: "double_integrator".into(), spec: String::new() },
            error: ErrorMapKind::Difference,
            state_vars: vec!["x".into(), "v".into()],
            input_vars: vec!["u".into()],
            ref_state_vars: vec!["x_r".into(), "v_r".into()],
            ref_input_vars: vec!["u_r".into()],
            error_vars: vec!["e_x".into(), "e_v".into()],
            disturbance_vars: vec![],
            time_varying: false,
            horizon: None,
            v,
            beta,
            k: vec![k],
            region: Region::constant(&NamedBox::new().with("v_r", -1.0, 1.0).unwrap().with("u_r", -0.5, 0.5).unwrap()),
            input_bounds: vec![Interval::new(-1.0, 1.0)],
            disturbance_bounds: vec![],
            tracking_bounds: vec![Some(Interval::new(-0.4, 0.4)), Some(Interval::new(-0.4, 0.4))],
            certificate: Certificate::default(),
            extra: Default::default(),
        }
    }

    fn lqr_v() -> Polynomial {
        let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
        let r3 = 3f64.sqrt();
        &(&(r3 * &e0.pow(2)) + &(2.0 * &(&e0 * &e1))) + &(r3 * &e1.pow(2))
    }

    fn opts(trials: u64, threads: usize) -> VerifyOptions {
        VerifyOptions { trials, threads, duration: 2.0, ..VerifyOptions::default() }
    }

    #[test]
    fn a_true_funnel_has_no_escapes() {
        let sys = System::builtin("double_integrator").unwrap();
        let mut g = lqr_generator(lqr_v(), 0.14);
        let r = verify_and_record(&mut g, &sys, &opts(200, 0)).unwrap();
        assert!(r.passed(), "{r:?}");
        assert_eq!(r.clipped_samples, 0, "K̂ stays within U inside the funnel");
        // Trials start on the boundary: the level starts at 1 and only decreases.
        assert!(r.result.max_level > 0.999 && r.result.max_level <= 1.0 + 1e-6, "{}", r.result.max_level);
        assert_eq!(g.certificate.monte_carlo.as_ref().unwrap().trials, 200);
    }

    #[test]
    fn a_wrong_funnel_is_caught() {
        // V = e_x² + 0.1 e_v² is not a Lyapunov function of the closed loop:
        // V̇ = 1.8 e_x e_v − 0.35 e_v², positive on part of every level set.
        let sys = System::builtin("double_integrator").unwrap();
        let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
        let bad_v = &e0.pow(2) + &(0.1 * &e1.pow(2));
        let g = lqr_generator(bad_v, 0.02);
        let r = verify(&g, &sys, &opts(100, 0)).unwrap();
        assert!(r.result.funnel_escapes > 10, "{r:?}");
        let esc = r.first_escape.unwrap();
        assert!(esc.left_funnel && esc.level > 1.0);
    }

    #[test]
    fn a_raised_cancel_flag_stops_verification() {
        let g = lqr_generator(lqr_v(), 0.14);
        let sys = System::builtin("double_integrator").unwrap();
        let cancel = crate::cancel::CancelFlag::new();
        let o = VerifyOptions { cancel: Some(cancel.clone()), ..opts(50, 2) };
        assert!(verify(&g, &sys, &o).is_ok(), "not raised: runs to the end");
        cancel.cancel();
        assert!(matches!(verify(&g, &sys, &o), Err(CoreError::Interrupted)));
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let sys = System::builtin("double_integrator").unwrap();
        let g = lqr_generator(lqr_v(), 0.14);
        let a = verify(&g, &sys, &opts(20, 1)).unwrap();
        let b = verify(&g, &sys, &opts(20, 2)).unwrap();
        assert_eq!(a.result, b.result);
        assert_eq!(a.truncated_references, b.truncated_references);
    }

    #[test]
    fn references_stay_in_the_region() {
        let sys = System::builtin("double_integrator").unwrap();
        let g = lqr_generator(lqr_v(), 0.14);
        let o = opts(1, 1);
        let plan = TrialPlan::new(&g, &sys, &o).unwrap();
        for trial in 0..50 {
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            rng.set_stream(trial);
            let (xr0, refs, _) = plan.reference(&mut rng).unwrap();
            let tr = crate::simulate::simulate_reference(&sys, &xr0, &refs, 1e-3).unwrap();
            for k in 0..tr.len() {
                let (v, u) = (tr.ref_state(k)[1], tr.ref_input(k)[0]);
                assert!((-1.0 - 1e-9..=1.0 + 1e-9).contains(&v), "v_r = {v}");
                assert!((-0.5..=0.5).contains(&u), "u_r = {u}");
            }
        }
    }

    #[test]
    fn time_varying_generators_run_their_horizon_inside_shrinking_bounds() {
        // V = (1 + 0.1 t)·eᵀPe: V̇ = 0.1 eᵀPe − (1 + 0.1t) eᵀ(Q + KᵀK)e < 0 because
        // λ_min(Q + KᵀK) ≈ 1.0 > 0.1·λ_max(P) ≈ 0.27; its level sets lie inside the LQR ones,
        // so the input bound still holds. u_r is bounded by ±0.5(1 − t) on [0, 1].
        use crate::region::{RegionBound, TimePolynomial};
        let sys = System::builtin("double_integrator").unwrap();
        let mut g = lqr_generator(&(&Polynomial::constant(1.0) + &(0.1 * &Polynomial::var("t"))) * &lqr_v(), 0.14);
        g.time_varying = true;
        g.horizon = Some(1.0);
        g.region = Region::new(
            vec![RegionBound {
                name: "u_r".into(),
                lower: TimePolynomial(vec![-0.5, 0.5]),
                upper: TimePolynomial(vec![0.5, -0.5]),
            }],
            Some(1.0),
        )
        .unwrap();
        let o = opts(100, 0);
        let r = verify(&g, &sys, &o).unwrap();
        assert!(r.passed(), "{r:?}");
        let plan = TrialPlan::new(&g, &sys, &o).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (_, refs, _) = plan.reference(&mut rng).unwrap();
        assert!((refs.duration() - 1.0).abs() < 1e-9, "runs the whole horizon");
        let mut t = 0.0;
        for (dur, u) in refs.segments() {
            // Constant on the segment and inside the bounds at its end, where they are tightest.
            assert!(u[0].abs() <= 0.5 * (1.0 - (t + dur)) + 1e-12, "u_r = {} on [{t}, {}]", u[0], t + dur);
            t += dur;
        }
    }

    #[test]
    fn references_are_not_cut_short_in_a_tight_viability_kernel() {
        // x_r ∈ [−0.5, 0.5], v_r ∈ [−1, 1], |u_r| ≤ 0.566: from full speed the reference cannot
        // stop inside, so only a lens of states is viable and random inputs alone get trapped.
        let sys = System::builtin("double_integrator").unwrap();
        let mut g = lqr_generator(lqr_v(), 0.14);
        g.region = Region::constant(
            &NamedBox::new()
                .with("x_r", -0.5, 0.5)
                .unwrap()
                .with("v_r", -1.0, 1.0)
                .unwrap()
                .with("u_r", -0.566, 0.566)
                .unwrap(),
        );
        let o = VerifyOptions { duration: 3.0, ..opts(1, 1) };
        let plan = TrialPlan::new(&g, &sys, &o).unwrap();
        for trial in 0..100 {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            rng.set_stream(trial);
            let (xr0, refs, truncated) = plan.reference(&mut rng).unwrap();
            assert!(!truncated, "trial {trial} was cut short");
            let tr = crate::simulate::simulate_reference(&sys, &xr0, &refs, 1e-3).unwrap();
            for k in 0..tr.len() {
                let x = tr.ref_state(k)[0];
                assert!((-0.5 - 1e-9..=0.5 + 1e-9).contains(&x), "trial {trial}: x_r = {x}");
            }
        }
    }

    #[test]
    fn mismatched_system_and_bad_options_are_errors() {
        let g = lqr_generator(lqr_v(), 0.14);
        let pendulum = System::builtin("pendulum").unwrap();
        assert!(verify(&g, &pendulum, &opts(1, 1)).unwrap_err().to_string().contains("pendulum"));
        let sys = System::builtin("double_integrator").unwrap();
        let bad = VerifyOptions { dt: f64::NAN, ..opts(1, 1) };
        assert!(verify(&g, &sys, &bad).is_err());
        assert!(verify(&g, &sys, &opts(0, 1)).is_err());
    }

    #[test]
    fn nonsense_and_oversized_checks_are_refused_naming_the_option_and_limit() {
        let o = VerifyOptions::default();
        assert!(o.check(3.0).is_ok());
        for (opts, duration, words) in [
            (VerifyOptions { trials: 0, ..o.clone() }, 3.0, &["trials = 0"][..]),
            (o.clone(), 1e-3, &["duration = 0.001", "dt = 0.002"][..]),
            (o.clone(), 0.0, &["duration = 0", "shorter than one integration step"][..]),
            (o.clone(), f64::NAN, &["duration = NaN", "finite"][..]),
            (o.clone(), f64::INFINITY, &["duration = inf"][..]),
            (o.clone(), 1e4, &["duration = 10000", "1e6", "steps"][..]),
            (VerifyOptions { trials: 10_000_000, ..o.clone() }, 3.0, &["trials = 10000000", "1e10"][..]),
        ] {
            let e = opts.check(duration).unwrap_err().to_string();
            for w in words {
                assert!(e.contains(w), "{duration}: `{w}` missing from: {e}");
            }
        }
        // One step exactly is allowed, and the limits are inclusive.
        assert!(o.check(o.dt).is_ok());
        assert!(VerifyOptions { trials: 10_000, ..o.clone() }.check(1999.0).is_ok());
    }

    #[test]
    fn the_result_records_the_duration_and_progress_counts_every_run() {
        let g = lqr_generator(lqr_v(), 0.14);
        let sys = System::builtin("double_integrator").unwrap();
        let counter = Arc::new(AtomicU64::new(0));
        let o = VerifyOptions { progress: Some(counter.clone()), duration: 0.5, ..opts(7, 2) };
        let r = verify(&g, &sys, &o).unwrap();
        assert_eq!(r.result.duration, Some(0.5));
        assert_eq!(counter.load(Ordering::Relaxed), 7);
    }
}
