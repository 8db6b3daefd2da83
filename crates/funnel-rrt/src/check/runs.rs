//! The closed-loop runs of both plan checkers ([`super::workspace`], [`super::coords`]): the
//! true system along a plan of either dimension, each segment's `K̂` at its clock, from the
//! start of each trial.

use super::report::CheckOptions;
use crate::plan::{Plan, PlanError};
use funnel_core::{
    boundary_point, gaussian, simulate_closed_loop, DisturbanceSchedule, FunnelEvaluator, Integrator, ReferenceInputs,
    System, Trajectory,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A plan ready for closed-loop runs: its held reference inputs, the segments' start times.
pub(crate) struct Runs<'a, S> {
    plan: &'a Plan<S>,
    system: &'a System,
    evaluators: &'a [FunnelEvaluator],
    reference: ReferenceInputs,
    starts: Vec<f64>,
}

impl<'a, S> Runs<'a, S> {
    pub(crate) fn new(
        plan: &'a Plan<S>,
        system: &'a System,
        evaluators: &'a [FunnelEvaluator],
    ) -> Result<Self, PlanError> {
        let pieces: Vec<(f64, Vec<f64>)> =
            plan.segments.iter().flat_map(|s| s.inputs.iter().map(move |u| (s.dt, u.clone()))).collect();
        let reference = ReferenceInputs::new(pieces).map_err(|e| PlanError::Evaluation(e.to_string()))?;
        let starts = plan.segments.iter().map(|s| s.t0).collect();
        Ok(Runs { plan, system, evaluators, reference, starts })
    }

    /// `(segment, clock)` in force at plan time `t`: the segment with the largest start ≤ `t`.
    pub(crate) fn segment_at(&self, t: f64) -> (usize, f64) {
        let k = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let s = &self.plan.segments[k];
        (k, s.clock0 + (t - s.t0).max(0.0))
    }

    /// The evaluator of the generator in force at plan time `t`, and its clock.
    pub(crate) fn evaluator_at(&self, t: f64) -> (&FunnelEvaluator, f64) {
        let (k, clock) = self.segment_at(t);
        (&self.evaluators[self.plan.segments[k].generator], clock)
    }

    /// Run `trial` (its own random stream of `opts.seed`): trial 0 from the true start, the
    /// others from the boundary of the first funnel's sublevel set `{V̂ ≤ level·β}` (the funnel
    /// scaled by `√level`: exact for quadratic forms, and `level = 1` is the funnel itself) or,
    /// on even trials, inside it, along a random direction; under a random disturbance
    /// schedule; RK4 at `opts.dt`.
    pub(crate) fn run(&self, trial: u64, level: f64, opts: &CheckOptions) -> Result<Trajectory, PlanError> {
        let (plan, sys) = (self.plan, self.system);
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        rng.set_stream(trial);
        let n = sys.n_states();
        let xr0 = &plan.segments[0].states[0];
        let first = &self.evaluators[plan.segments[0].generator];
        let x0 = if trial == 0 {
            plan.start.clone()
        } else {
            let dir: Vec<f64> = (0..first.num_errors()).map(|_| gaussian(&mut rng)).collect();
            let mut e0 = boundary_point(first, xr0, &dir).map_err(|e| PlanError::Evaluation(e.to_string()))?;
            let mut s = level.sqrt();
            if trial.is_multiple_of(2) {
                s *= rng.gen_range(0.0..1.0);
            }
            e0.iter_mut().for_each(|e| *e *= s);
            let mut x = vec![0.0; n];
            sys.state_from_error(&e0, xr0, &mut x);
            x
        };
        let dist = DisturbanceSchedule::random(&mut rng, &sys.disturbance_bounds, plan.duration, (0.1, 0.6));
        let mut e = vec![0.0; n];
        let mut feedback = |t: f64, x: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]| {
            let (ev, clock) = self.evaluator_at(t);
            sys.error(x, xr, &mut e);
            // Dimensions were validated with the generators.
            let _ = ev.feedback(clock, &e, xr, ur, u);
        };
        let mut disturbance = |t: f64, _x: &[f64], dd: &mut [f64]| dist.at(t, dd);
        simulate_closed_loop(
            sys,
            &x0,
            xr0,
            &self.reference,
            &mut feedback,
            &mut disturbance,
            Integrator::Rk4 { dt: opts.dt },
        )
        .map_err(|e| PlanError::Evaluation(e.to_string()))
    }
}
