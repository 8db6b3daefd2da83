//! `funnel prove`: attaches a proof to a generator file as it is — its `V̂`, `β`, `K̂`, region
//! and shells fixed — and seals it ([`funnel_synth::proof::prove_generator`]): for files
//! written before proofs were recorded, or a controller designed elsewhere. The result passes
//! `funnel check`; the write is atomic.

use anyhow::{Context, Result};
use clap::Args;
use funnel_core::FunnelGenerator;
use funnel_sos::settings::SosSettings;
use funnel_synth::proof::{check_generator, prove_generator};
use std::path::PathBuf;

/// Arguments of `funnel prove`.
#[derive(Args)]
pub(crate) struct ProveArgs {
    /// The generator file (funnelgen.generator/1).
    pub generator: PathBuf,
    /// Where to write the proved file (default: in place).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `funnel prove`; `Ok(false)` when no proof was found.
pub(crate) fn run(a: &ProveArgs) -> Result<bool> {
    let out = a.output.clone().unwrap_or_else(|| a.generator.clone());
    let inputs: Vec<&std::path::Path> = if a.output.is_some() { vec![a.generator.as_path()] } else { Vec::new() };
    crate::args::check_output(&out, &inputs)?;
    let text = std::fs::read_to_string(&a.generator).with_context(|| format!("reading {}", a.generator.display()))?;
    // The seal is not compared: proving certifies the file as it is now, edits included.
    let g = FunnelGenerator::from_json_unsealed(&text).with_context(|| a.generator.display().to_string())?;
    let started = std::time::Instant::now();
    match prove_generator(&g, &SosSettings::default()) {
        Ok(p) => {
            let r = check_generator(&p).map_err(|e| anyhow::anyhow!("the attached proof does not check: {e}"))?;
            crate::args::save_generator(&p, &out)?;
            outln!(
                "proved `{}` in {:.2} s: γ = {:.4e}; {}",
                p.name,
                started.elapsed().as_secs_f64(),
                p.certificate.gamma.unwrap_or(f64::NAN),
                super::check::report_text(&p, &r)
            );
            outln!("wrote {}", out.display());
            Ok(true)
        }
        Err(e) => {
            outln!("no proof for `{}`: {e}; nothing written", g.name);
            Ok(false)
        }
    }
}
