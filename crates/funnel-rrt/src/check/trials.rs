//! The closed-loop runs of both checkers, on worker threads.

use super::report::CheckOptions;
use crate::plan::PlanError;

/// Runs `run(trial)` for every trial `0..opts.trials` on `opts.threads` workers (0: all
/// cores), stopping before the next run when the cancel flag is raised; the outcomes in trial
/// order. Both checkers' closed-loop runs go through it.
pub(crate) fn run_trials<T: Send>(
    opts: &CheckOptions,
    run: impl Fn(u64) -> Result<T, PlanError> + Sync,
) -> Result<Vec<T>, PlanError> {
    let threads = match opts.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .max(1);
    let outcomes: Vec<Result<Vec<(u64, T)>, PlanError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads as u64)
            .map(|w| {
                let run = &run;
                s.spawn(move || {
                    (w..opts.trials)
                        .step_by(threads)
                        .map(|i| {
                            if opts.cancel.as_ref().is_some_and(funnel_core::CancelFlag::is_cancelled) {
                                return Err(PlanError::Interrupted);
                            }
                            run(i).map(|o| (i, o))
                        })
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|_| Err(PlanError::WorkerPanicked))).collect()
    });
    let mut all = Vec::new();
    for o in outcomes {
        all.extend(o?);
    }
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().map(|(_, o)| o).collect())
}
