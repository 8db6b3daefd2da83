//! `funnel verify`: the Monte Carlo check of a generator file, written into its certificate.
//!
//! Before any run: `--trials`/`--duration` are checked against the limits of
//! [`funnel_core::verify()`] (at least one run, a duration of at least one step and at most
//! [`funnel_core::verify::MAX_RUN_STEPS`] steps, at most [`funnel_core::verify::MAX_TOTAL_STEPS`]
//! steps in all), the file is read through [`FunnelGenerator::load`] (the one validation path
//! the Python package uses too), and its folder is checked to take the write-back. The
//! write-back is atomic and keeps every field of the file this version does not know.

use super::synth::Heartbeat;
use anyhow::{Context, Result};
use clap::Args;
use funnel_core::{verify_and_record, FunnelGenerator, System, VerifyOptions, VerifyReport};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Exit code when some run escaped the funnel or the tracking box.
pub(crate) const EXIT_ESCAPES: u8 = 4;

/// Arguments of `funnel verify`.
#[derive(Args)]
pub(crate) struct VerifyArgs {
    /// The generator file (funnelgen.generator/1); its certificate is updated in place.
    pub generator: PathBuf,
    /// Number of closed-loop runs.
    #[arg(long, default_value_t = 10_000)]
    pub trials: u64,
    /// Seed of the random references, disturbances and initial errors.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of a run in seconds (time-invariant generators; time-varying ones run their
    /// horizon): at least one step (0.002 s), at most 2000 s.
    #[arg(long, default_value_t = 3.0)]
    pub duration: f64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Do not write the result into the generator file.
    #[arg(long)]
    pub no_write: bool,
}

/// The system a generator was computed for.
pub(crate) fn system_of(g: &FunnelGenerator) -> Result<System> {
    g.system().context("the generator's system")
}

/// Runs the check on a loaded generator and prints the summary; returns the report.
///
/// Progress goes to stderr as a line at least every [`super::synth::HEARTBEAT`] when stderr is
/// not a terminal (runs done of the total), and as a spinner with the count on a terminal.
pub(crate) fn check(g: &mut FunnelGenerator, opts: &VerifyOptions, json: bool) -> Result<VerifyReport> {
    let system = system_of(g)?;
    opts.check(opts.run_duration(g)).context("the Monte Carlo check")?;
    let done = Arc::new(AtomicU64::new(0));
    let opts = VerifyOptions { progress: Some(done.clone()), ..opts.clone() };
    let total = opts.trials;
    let r = std::thread::scope(|s| {
        let finished = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let watch = {
            let (done, finished) = (done.clone(), finished.clone());
            s.spawn(move || {
                let terminal = std::io::stderr().is_terminal();
                let bar = if terminal { indicatif::ProgressBar::new(total) } else { indicatif::ProgressBar::hidden() };
                bar.set_style(
                    indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {pos}/{len} runs")
                        .expect("valid template"),
                );
                let plain = (!terminal).then(|| Heartbeat::start(&format!("0 of {total} runs")));
                while !finished.load(Ordering::Relaxed) {
                    let n = done.load(Ordering::Relaxed);
                    bar.set_position(n);
                    if let Some(h) = &plain {
                        h.status(format!("{n} of {total} runs done"));
                    }
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
                bar.finish_and_clear();
            })
        };
        let r = verify_and_record(g, &system, &opts);
        finished.store(true, Ordering::Relaxed);
        let _ = watch.join();
        r
    })?;
    if json {
        let first = r.first_escape.as_ref().map(|e| {
            serde_json::json!({"trial": e.trial, "t": e.t, "level": e.level, "error": e.error,
                               "ref_state": e.ref_state, "left_funnel": e.left_funnel})
        });
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "generator": g.name, "trials": r.result.trials, "seed": r.result.seed,
                "funnel_escapes": r.result.funnel_escapes, "tracking_escapes": r.result.tracking_escapes,
                "max_level": r.result.max_level, "truncated_references": r.truncated_references,
                "clipped_samples": r.clipped_samples, "seconds": r.seconds, "first_escape": first,
                "passed": r.passed(),
            }))?
        );
    } else {
        outln!(
            "verify `{}`: {} runs of the true closed loop (seed {}), {:.1} s",
            g.name,
            r.result.trials,
            r.result.seed,
            r.seconds
        );
        outln!("  funnel escapes    {}", r.result.funnel_escapes);
        outln!("  tracking escapes  {}", r.result.tracking_escapes);
        outln!("  max V/beta        {:.6}", r.result.max_level);
        outln!("  input clipping    {} samples", r.clipped_samples);
        if r.truncated_references > 0 {
            outln!("  truncated refs    {} (checked over the part generated)", r.truncated_references);
        }
        if let Some(e) = &r.first_escape {
            outln!(
                "  first escape      trial {} at t = {:.3}: V/beta = {:.6}, e = {:?}, x_r = {:?}",
                e.trial,
                e.t,
                e.level,
                e.error,
                e.ref_state
            );
        }
        outln!("  result            {}", if r.passed() { "PASS" } else { "FAIL" });
    }
    Ok(r)
}

/// Runs `funnel verify`; `Ok(false)` when some run escaped.
pub(crate) fn run(a: &VerifyArgs) -> Result<bool> {
    let opts = VerifyOptions { trials: a.trials, seed: a.seed, duration: a.duration, ..VerifyOptions::default() };
    // The flags themselves, whatever the generator: a time-varying one runs its horizon
    // instead of --duration, but a nonsense --duration is still refused.
    opts.check(a.duration).map_err(|e| match e {
        funnel_core::CoreError::Domain(m) => anyhow::anyhow!("--trials/--duration: {m}"),
        other => other.into(),
    })?;
    let mut g = FunnelGenerator::load(&a.generator)?;
    if !a.no_write {
        // The write-back replaces the file itself: only the folder must take new files.
        crate::args::check_output(&a.generator, &[])?;
    }
    let r = check(&mut g, &opts, a.json)?;
    if !a.no_write {
        crate::args::save_generator(&g, &a.generator)?;
    }
    Ok(r.passed())
}
