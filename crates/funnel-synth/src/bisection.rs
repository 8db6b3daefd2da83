//! Bisection over the region scale `p`: the largest `p` whose alternation ends in a checked
//! certificate, reported as the bracket `[p_certified, p_failed]`.
//!
//! `p_max` is tried first (if it certifies, the region saturates at `R^max`); then the bracket
//! `[0, p_max]` is halved until its width is at most `bisection_tol`, or after
//! [`MAX_BISECTION_STEPS`] halvings whatever `p_max` and `bisection_tol` are (the bracket is
//! then reported as it stands). With `k` threads each round tries `k` scales at once and cuts
//! the bracket into `k + 1` parts ([`bisect`]). Each attempt starts from
//! the best certified `V̂` so far (the LQR quadratic before the first certificate). A bracket
//! does not close on a failure far from a certificate tried from a smaller scale's
//! certificate: that scale is tried once more from the certificate at the bracket's lower end,
//! and the bisection goes on above it if that certifies (`owes_retry`). Both SOS programs
//! are compiled once; an attempt only changes parameter values.

use super::alternation::{attempt, AttemptOutcome, CertifiedSolution, Steps};
use super::problem::Formulation;
use super::spec::SynthesisSpec;
use super::{ProgressEvent, SdpRecord};
use crate::error::Result;

/// Most halvings of the bracket: `p_max·2⁻⁴⁰` is below `10⁻¹²·p_max`, far finer than any
/// certificate resolves, so the cap only stops a `bisection_tol` too small to reach (the
/// default `0.005` with `p_max = 1` takes 8 halvings).
pub const MAX_BISECTION_STEPS: usize = 40;

/// A failed attempt, as the bisection remembers it.
struct Failure {
    /// Its region scale.
    p: f64,
    /// The certified scale whose `V̂` it started from (`None`: the LQR start).
    p_from: Option<f64>,
    /// It ended far from a certificate: best `γ ≥ shape_search_gap` (or none), so without
    /// the shape search.
    far: bool,
}

/// Whether the closed bracket `[lo, hi]` still owes `hi` a try from `lo`'s certificate.
///
/// The alternation is local: a failure says only that no certificate was found from the start
/// it had. When `hi`'s last attempt started from a certificate below `lo` and ended far from a
/// certificate, the certificates found since, within `bisection_tol` below it, contradict it,
/// so `hi` is tried once more from `lo`'s certificate (and the bisection goes on above `hi` if
/// that certifies). From `examples/pendulum_cubic.toml` with `p_max = 0.7505`, p = 0.6567 failed
/// at γ = 0.065 from the certificate at 0.5629 and the bracket closed at [0.6563, 0.6567]; the
/// retry certified 0.6567 and the bisection went on to 0.7428. A near miss has had the shape
/// search and is not retried: retrying those too lifted `examples/bicycle_plain.toml` from 0.793
/// to 0.801 but cost the vehicle's `examples/bicycle.toml` 36 SDPs (52 to 88) for nothing
/// (docs/GUIDE.md §3).
///
/// Returns the scale the failed attempt started from (`Some(None)`: the LQR start) when the
/// retry is owed.
fn owes_retry(failures: &[Failure], hi: f64, lo: f64) -> Option<Option<f64>> {
    let last = failures.iter().rev().find(|x| x.p == hi)?;
    (last.far && last.p_from.is_none_or(|f| f < lo)).then_some(last.p_from)
}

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

impl BisectionResult {
    /// The largest certified `p`.
    pub fn p_certified(&self) -> Option<f64> {
        self.best.as_ref().map(|(p, _)| *p)
    }
}

/// The region scales one round tries: `p_max` and `p_max·i/k` in the first round, then `k`
/// points splitting the bracket `[lo, hi]` into `k + 1` equal parts (the midpoint for one).
fn probes(lo: f64, hi: Option<f64>, p_max: f64, k: usize) -> Vec<f64> {
    match hi {
        None => (0..k).map(|i| p_max * (k - i) as f64 / k as f64).rev().collect(),
        Some(hi) => (1..=k).map(|i| lo + (hi - lo) * i as f64 / (k + 1) as f64).collect(),
    }
}

/// Runs the bisection, with one probe per compiled program in `steps` each round (run in
/// parallel on as many threads; one program: the plain bisection).
///
/// With `k` probes the bracket shrinks `k + 1`-fold per round instead of 2-fold. The outcome
/// does not depend on which probe finishes first: every probe of a round starts from the same
/// `V̂`s, and the bracket is updated from the round's outcomes in `p` order.
pub fn bisect(
    steps: &mut [Steps],
    f: &Formulation,
    spec: &SynthesisSpec,
    records: &mut Vec<SdpRecord>,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<BisectionResult> {
    let k = steps.len().max(1);
    let mut best: Option<(f64, CertifiedSolution)> = None;
    let mut p_failed: Option<f64>;
    let mut attempts = Vec::new();
    // Every failed scale, the latest attempt last.
    let mut failures: Vec<Failure> = Vec::new();
    let mut failed_best: Option<funnel_core::Polynomial> = None;
    let mut rounds = 0;
    let mut capped = false;
    let mut ps = probes(0.0, None, spec.p_max, k);
    loop {
        let from_p = best.as_ref().map(|(p, _)| *p);
        // Start from the certified V̂ of the largest certified p (the LQR quadratic before
        // the first), or from the best V̂ of the smallest failed p if its K̂ step does better
        // here: it nearly certified a larger region, so it often certifies this one at once.
        let mut starts = vec![best.as_ref().map_or_else(|| f.lqr_v.clone(), |(_, c)| c.v.clone())];
        // (Not twice the same V̂: its K̂ step would be solved twice.)
        if let Some(v) = failed_best.as_ref().filter(|v| !v.approx_eq_relative(&starts[0], 1e-12)) {
            starts.push(v.clone());
        }
        let outs = run_round(steps, f, spec, &ps, &starts, records, progress)?;
        for (&p, out) in ps.iter().zip(outs) {
            progress(&ProgressEvent::AttemptFinished {
                p,
                certified: out.certified.is_some(),
                best_gamma: out.best_gamma,
                reason: out.reason.clone(),
            });
            attempts.push(out);
        }
        // The largest certified p, then the smallest failed p above it.
        let round = &attempts[attempts.len() - ps.len()..];
        if let Some(c) = round.iter().rev().find(|a| a.certified.is_some()) {
            if best.as_ref().is_none_or(|(p, _)| c.p > *p) {
                best = Some((c.p, c.certified.clone().expect("certified")));
            }
        }
        failures.extend(round.iter().filter(|a| a.certified.is_none()).map(|a| Failure {
            p: a.p,
            p_from: from_p,
            far: !a.near_miss(spec.shape_search_gap),
        }));
        let lo = best.as_ref().map_or(0.0, |(p, _)| *p);
        p_failed = failures.iter().map(|x| x.p).filter(|p| *p > lo).min_by(f64::total_cmp);
        if let Some(fail) = round.iter().find(|a| a.certified.is_none() && a.p > lo) {
            // Only a near miss is worth an extra K̂ step at the next p.
            failed_best = fail.best_v.clone().filter(|_| fail.near_miss(spec.shape_search_gap));
        }
        let Some(hi) = p_failed else { break };
        let next = if hi - lo > spec.bisection_tol {
            probes(lo, p_failed, spec.p_max, k)
        } else if let Some(first_from) = best.as_ref().and_then(|_| owes_retry(&failures, hi, lo)) {
            progress(&ProgressEvent::Retry { p: hi, from: lo, first_from });
            vec![hi]
        } else {
            break;
        };
        if rounds == MAX_BISECTION_STEPS {
            // (Capped only if the bracket is still wider than the tolerance, not when the
            // cap stops a retry.)
            capped = hi - lo > spec.bisection_tol;
            break;
        }
        rounds += 1;
        ps = next;
    }
    Ok(BisectionResult { best, p_failed, attempts, capped })
}

/// One round: an attempt at every `p` of `ps`, the `i`-th with `steps[i]`. One attempt runs
/// on this thread; several run on scoped threads, whose progress events are forwarded to
/// `progress` here (on this thread, so the callback need not be `Send`) and whose SDP records
/// are appended in `p` order.
fn run_round(
    steps: &mut [Steps],
    f: &Formulation,
    spec: &SynthesisSpec,
    ps: &[f64],
    starts: &[funnel_core::Polynomial],
    records: &mut Vec<SdpRecord>,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<Vec<AttemptOutcome>> {
    for &p in ps {
        progress(&ProgressEvent::AttemptStarted { p });
    }
    if ps.len() == 1 {
        return Ok(vec![attempt(&mut steps[0], f, spec, ps[0], starts, records, progress)?]);
    }
    let (tx, rx) = std::sync::mpsc::channel::<ProgressEvent>();
    let results = std::thread::scope(|scope| {
        let handles: Vec<_> = steps
            .iter_mut()
            .zip(ps)
            .map(|(st, &p)| {
                let tx = tx.clone();
                scope.spawn(move || {
                    let mut recs = Vec::new();
                    let mut send = |ev: &ProgressEvent| {
                        let _ = tx.send(ev.clone());
                    };
                    attempt(st, f, spec, p, starts, &mut recs, &mut send).map(|out| (out, recs))
                })
            })
            .collect();
        drop(tx);
        // Ends when every worker has dropped its sender, that is, has finished.
        for ev in rx {
            progress(&ev);
        }
        handles.into_iter().map(|h| h.join().expect("an attempt panicked")).collect::<Vec<_>>()
    });
    let mut outs = Vec::with_capacity(ps.len());
    for r in results {
        let (out, recs) = r?;
        records.extend(recs);
        outs.push(out);
    }
    Ok(outs)
}

#[cfg(test)]
mod tests {
    use super::{owes_retry, probes, Failure};

    #[test]
    fn only_a_far_failure_tried_from_below_the_bracket_is_retried_and_only_once() {
        let f = |p, p_from, far| Failure { p, p_from, far };
        // Far from a certificate, started from the certificate at 0.5, bracket [0.6646, 0.6667].
        assert_eq!(owes_retry(&[f(0.6667, Some(0.5), true)], 0.6667, 0.6646), Some(Some(0.5)));
        // From the LQR start.
        assert_eq!(owes_retry(&[f(0.6667, None, true)], 0.6667, 0.6646), Some(None));
        // A near miss has had the shape search: no retry.
        assert_eq!(owes_retry(&[f(0.6667, Some(0.5), false)], 0.6667, 0.6646), None);
        // Already tried from the bracket's lower end.
        assert_eq!(owes_retry(&[f(0.6667, Some(0.6646), true)], 0.6667, 0.6646), None);
        // The latest attempt counts: once retried from 0.6646, not again.
        let both = [f(0.6667, Some(0.5), true), f(0.6667, Some(0.6646), true)];
        assert_eq!(owes_retry(&both, 0.6667, 0.6646), None);
        // A scale that never failed owes nothing.
        assert_eq!(owes_retry(&[f(0.7, Some(0.5), true)], 0.6667, 0.6646), None);
    }

    #[test]
    fn one_probe_is_the_plain_bisection() {
        assert_eq!(probes(0.0, None, 1.0, 1), [1.0]);
        assert_eq!(probes(0.0, Some(1.0), 1.0, 1), [0.5]);
        assert_eq!(probes(0.5, Some(0.75), 1.0, 1), [0.625]);
    }

    #[test]
    fn k_probes_split_the_bracket_into_k_plus_one_parts() {
        assert_eq!(probes(0.0, None, 1.0, 2), [0.5, 1.0]);
        let p = probes(0.5, Some(1.0), 1.0, 2);
        assert!((p[0] - 2.0 / 3.0).abs() < 1e-15 && (p[1] - 5.0 / 6.0).abs() < 1e-15, "{p:?}");
        let p = probes(0.0, Some(1.0), 2.0, 3);
        assert_eq!(p, [0.25, 0.5, 0.75]);
    }
}
