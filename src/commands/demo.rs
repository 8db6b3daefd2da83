//! `funnel demo`: the main job of the README's first command. Synthesises the pendulum funnel
//! generator from the built-in spec (examples/pendulum.toml, embedded), prints the summary,
//! checks it by simulation and writes the generator file.

use super::synth::{print_summary, synthesize_with_progress};
use super::verify::check;
use anyhow::{bail, Context, Result};
use clap::Args;
use funnel_core::{System, VerifyOptions};
use funnel_sos::synthesis::SynthesisSpec;
use std::path::PathBuf;

/// Arguments of `funnel demo`.
#[derive(Args)]
pub struct DemoArgs {
    /// Where to write the generator.
    #[arg(short, long, default_value = "out/pendulum.json")]
    pub output: PathBuf,
    /// Monte Carlo runs of the check.
    #[arg(long, default_value_t = 2000)]
    pub trials: u64,
}

/// Runs the demo.
pub fn run(a: &DemoArgs) -> Result<()> {
    let system = System::builtin("pendulum")?;
    println!("funnelgen demo: a certified funnel generator for the inverted pendulum (DESIGN §5)");
    println!("  θ̇ = ω − 0.2 sin θ, ω̇ = sin θ + u, |u| ≤ 1.15; reference θ̇_r = ω_r, ω̇_r = u_r");
    println!("  tracking |θ − θ_r| ≤ 0.2, |ω − ω_r| ≤ 0.2; region θ_r ∈ [−0.5, 0.5], ω_r ∈ [−1, 1], u_r as large as certifiable\n");
    let spec = SynthesisSpec::from_system(&system)?;
    let r = synthesize_with_progress(&system, &spec, false)?;
    print_summary(&r, &spec);
    let Some(mut g) = r.generator else {
        bail!("no certificate was found; nothing written");
    };
    println!();
    check(&mut g, &VerifyOptions { trials: a.trials, ..VerifyOptions::default() }, false)?;
    if let Some(dir) = a.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    g.save(&a.output)?;
    println!("\nwrote {} (certified: {})", a.output.display(), g.certificate.is_certified());
    Ok(())
}
