//! `funnel verify`: the Monte Carlo check of a generator file, written into its certificate.

use anyhow::{Context, Result};
use clap::Args;
use funnel_core::{verify_and_record, FunnelGenerator, System, VerifyOptions, VerifyReport};
use std::path::PathBuf;

/// Exit code when some run escaped the funnel or the tracking box.
pub const EXIT_ESCAPES: u8 = 4;

/// Arguments of `funnel verify`.
#[derive(Args)]
pub struct VerifyArgs {
    /// The generator file (funnelgen.generator/1); its certificate is updated in place.
    pub generator: PathBuf,
    /// Number of closed-loop runs.
    #[arg(long, default_value_t = 10_000)]
    pub trials: u64,
    /// Seed of the random references, disturbances and initial errors.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of a run in seconds (time-invariant generators; time-varying ones run their horizon).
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
pub fn system_of(g: &FunnelGenerator) -> Result<System> {
    g.system().context("the generator's system")
}

/// Runs the check on a loaded generator and prints the summary; returns the report.
pub fn check(g: &mut FunnelGenerator, opts: &VerifyOptions, json: bool) -> Result<VerifyReport> {
    let system = system_of(g)?;
    let r = verify_and_record(g, &system, opts)?;
    if json {
        let first = r.first_escape.as_ref().map(|e| {
            serde_json::json!({"trial": e.trial, "t": e.t, "level": e.level, "error": e.error,
                               "ref_state": e.ref_state, "left_funnel": e.left_funnel})
        });
        println!(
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
        println!(
            "verify `{}`: {} runs of the true closed loop (seed {}), {:.1} s",
            g.name, r.result.trials, r.result.seed, r.seconds
        );
        println!("  funnel escapes    {}", r.result.funnel_escapes);
        println!("  tracking escapes  {}", r.result.tracking_escapes);
        println!("  max V/beta        {:.6}", r.result.max_level);
        println!("  input clipping    {} samples", r.clipped_samples);
        if r.truncated_references > 0 {
            println!("  truncated refs    {} (checked over the part generated)", r.truncated_references);
        }
        if let Some(e) = &r.first_escape {
            println!(
                "  first escape      trial {} at t = {:.3}: V/beta = {:.6}, e = {:?}, x_r = {:?}",
                e.trial, e.t, e.level, e.error, e.ref_state
            );
        }
        println!("  result            {}", if r.passed() { "PASS" } else { "FAIL" });
    }
    Ok(r)
}

/// Runs `funnel verify`; `Ok(false)` when some run escaped.
pub fn run(a: &VerifyArgs) -> Result<bool> {
    let mut g = FunnelGenerator::load(&a.generator)?;
    let opts = VerifyOptions { trials: a.trials, seed: a.seed, duration: a.duration, ..VerifyOptions::default() };
    let r = check(&mut g, &opts, a.json)?;
    if !a.no_write {
        g.save(&a.generator)?;
    }
    Ok(r.passed())
}
