//! `funnel check`: re-verifies generator files' proofs without a solver.
//!
//! Each file is read (its seal compared with its fields: an edited field is named), then every
//! condition its certificate claims is re-derived from the file's own spec and its `V̂/β`, `K̂`,
//! region and shells, and checked with the rigorous check at the stored points
//! ([`funnel_synth::proof::check_generator`]). Nothing is written.

use anyhow::Result;
use clap::Args;
use funnel_core::FunnelGenerator;
use funnel_synth::proof::{check_generator, ProofReport};
use std::path::{Path, PathBuf};

/// Arguments of `funnel check`.
#[derive(Args)]
pub(crate) struct CheckArgs {
    /// Generator files (funnelgen.generator/1).
    #[arg(required = true)]
    pub generators: Vec<PathBuf>,
    /// Print the result as JSON (one object per file).
    #[arg(long)]
    pub json: bool,
}

/// The check of one file: its report, or why it fails (reading it included).
pub(crate) fn check_file(path: &Path) -> std::result::Result<(FunnelGenerator, ProofReport), String> {
    let g = FunnelGenerator::load(path).map_err(|e| e.to_string())?;
    match check_generator(&g) {
        Ok(r) => Ok((g, r)),
        Err(e) => Err(e.to_string()),
    }
}

/// One line for a passing check.
pub(crate) fn report_text(g: &FunnelGenerator, r: &ProofReport) -> String {
    format!(
        "`{}`: PASS — {} programs re-derived, {} conditions re-checked without a solver (rigorous), smallest margin {:.3e}, {:.1} ms",
        g.name,
        r.programs,
        r.conditions.len(),
        r.min_margin(),
        r.time.as_secs_f64() * 1e3
    )
}

/// Runs `funnel check`; `Ok(false)` when some file fails.
pub(crate) fn run(a: &CheckArgs) -> Result<bool> {
    let mut all = true;
    let mut json = Vec::new();
    for path in &a.generators {
        let r = check_file(path);
        all &= r.is_ok();
        if a.json {
            json.push(match &r {
                Ok((g, r)) => serde_json::json!({
                    "file": path.display().to_string(), "generator": g.name, "passed": true,
                    "programs": r.programs, "conditions": r.conditions.len(), "min_margin": r.min_margin(),
                    "seconds": r.time.as_secs_f64(),
                }),
                Err(why) => serde_json::json!({"file": path.display().to_string(), "passed": false, "reason": why}),
            });
        } else {
            match &r {
                Ok((g, r)) => outln!("{}: {}", path.display(), report_text(g, r)),
                Err(why) => outln!("{}: FAIL — {why}", path.display()),
            }
        }
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    }
    Ok(all)
}
