//! The entry points, [`verify`] and [`verify_and_record`]: the trials spread over worker
//! threads (trial `i` on worker `i mod threads`), stopped by the cancel flag and counted by the
//! progress counter, and their outcomes summed into a [`VerifyReport`]. A file of its own: how
//! the work is scheduled and summed changes apart from what one trial does.

use super::options::VerifyOptions;
use super::report::VerifyReport;
use super::trial::{TrialOutcome, TrialPlan};
use crate::error::{CoreError, Result};
use crate::generator::{FunnelGenerator, MonteCarloResult};
use crate::system::System;
use std::sync::atomic::Ordering;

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
    // A sealed generator stays sealed: its seal must hold before the run (an edited generator
    // gets no fresh seal over its edit), and is made again over the new record.
    let sealed = generator.is_sealed();
    if sealed {
        generator.check_seal()?;
    }
    let report = verify(generator, system, opts)?;
    generator.certificate.monte_carlo = Some(report.result.clone());
    if sealed {
        generator.seal();
    }
    Ok(report)
}
