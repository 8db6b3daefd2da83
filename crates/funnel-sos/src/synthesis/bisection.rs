//! Bisection over the region scale `p`: the largest `p` whose alternation ends in a checked
//! certificate, reported as the bracket `[p_certified, p_failed]`.
//!
//! `p_max` is tried first (if it certifies, the region saturates at `R^max`); then the bracket
//! `[0, p_max]` is halved until its width is at most `bisection_tol`, or after
//! [`MAX_BISECTION_STEPS`] halvings whatever `p_max` and `bisection_tol` are (the bracket is
//! then reported as it stands). Each attempt starts from
//! the best certified `V̂` so far (the LQR quadratic before the first certificate). Both SOS
//! programs are compiled once; an attempt only changes parameter values.

use super::alternation::{attempt, AttemptOutcome, CertifiedSolution, Steps};
use super::problem::Formulation;
use super::spec::SynthesisSpec;
use super::{ProgressEvent, SdpRecord};
use crate::error::Result;

/// Most halvings of the bracket: `p_max·2⁻⁴⁰` is below `10⁻¹²·p_max`, far finer than any
/// certificate resolves, so the cap only stops a `bisection_tol` too small to reach (the
/// default `0.005` with `p_max = 1` takes 8 halvings).
pub const MAX_BISECTION_STEPS: usize = 40;

/// The result of the bisection.
pub struct BisectionResult {
    /// Largest certified `p` and its solution.
    pub best: Option<(f64, CertifiedSolution)>,
    /// Smallest `p` that failed.
    pub p_failed: Option<f64>,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptOutcome>,
    /// True if the bisection stopped at [`MAX_BISECTION_STEPS`] before the bracket reached
    /// `bisection_tol`.
    pub capped: bool,
}

/// Runs the bisection.
pub fn bisect(
    steps: &mut Steps,
    f: &Formulation,
    spec: &SynthesisSpec,
    records: &mut Vec<SdpRecord>,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<BisectionResult> {
    let mut best: Option<(f64, CertifiedSolution)> = None;
    let mut p_failed: Option<f64> = None;
    let mut attempts = Vec::new();
    let mut p = spec.p_max;
    let mut failed_best: Option<funnel_core::Polynomial> = None;
    let mut halvings = 0;
    let mut capped = false;
    loop {
        // Start from the certified V̂ of the largest certified p (the LQR quadratic before
        // the first), or from the best V̂ of the smallest failed p if its K̂ step does better
        // here: it nearly certified a larger region, so it often certifies this one at once.
        let mut starts = vec![best.as_ref().map_or_else(|| f.lqr_v.clone(), |(_, c)| c.v.clone())];
        if let Some(v) = failed_best.as_ref() {
            starts.push(v.clone());
        }
        progress(&ProgressEvent::AttemptStarted { p });
        let out = attempt(steps, f, spec, p, &starts, records, progress)?;
        progress(&ProgressEvent::AttemptFinished {
            p,
            certified: out.certified.is_some(),
            best_gamma: out.best_gamma,
            reason: out.reason.clone(),
        });
        match &out.certified {
            Some(c) => best = Some((p, c.clone())),
            None => {
                p_failed = Some(p);
                // Only a near miss is worth an extra K̂ step at the next p.
                failed_best = out.best_v.clone().filter(|_| out.best_gamma < spec.shape_search_gap);
            }
        }
        attempts.push(out);
        let lo = best.as_ref().map_or(0.0, |(p, _)| *p);
        let Some(hi) = p_failed else { break };
        if hi - lo <= spec.bisection_tol {
            break;
        }
        if halvings == MAX_BISECTION_STEPS {
            capped = true;
            break;
        }
        halvings += 1;
        p = 0.5 * (lo + hi);
    }
    Ok(BisectionResult { best, p_failed, attempts, capped })
}
