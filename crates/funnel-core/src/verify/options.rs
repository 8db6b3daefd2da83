//! What a check runs and the limits on its work: [`VerifyOptions`] with its defaults, and
//! [`VerifyOptions::check`], which refuses nonsense options and checks past [`MAX_RUN_STEPS`] or
//! [`MAX_TOTAL_STEPS`] before anything runs. A file of its own: the options and their limits are
//! what callers set, and they change apart from how the trials run.

use crate::error::{CoreError, Result};
use crate::generator::FunnelGenerator;
use std::sync::atomic::AtomicU64;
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
///
/// [`verify`]: super::verify()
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
    ///
    /// [`verify`]: super::verify()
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
    /// `duration` seconds (see the [module doc]): `trials ≥ 1`; `duration` finite and at least
    /// one step `dt`; at most [`MAX_RUN_STEPS`] steps per run and [`MAX_TOTAL_STEPS`] in all;
    /// `dt`, the segment range, the look-ahead and `level_tol` positive and finite. The
    /// messages name the option (`trials`, `duration`, …) and the limit.
    ///
    /// [module doc]: super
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
