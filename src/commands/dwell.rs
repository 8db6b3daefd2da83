//! `funnel dwell`: certifies that `V̂` decreases on a shell `c·β ≤ V̂ ≤ β` of a generator's
//! funnel for the references in a box (with `--growth`, a bound on its growth where it does
//! not decrease), and writes the shell into the generator's certificate
//! (`funnel_synth::shell`). Planners use it for the dwell time that makes switching
//! back between two generators sound, and growth bounds for short stretches that must end low
//! (docs/GUIDE.md §5).

use anyhow::{bail, Context, Result};
use clap::Args;
use funnel_core::{FunnelGenerator, NamedBox};
use funnel_rrt::shell_ladder::ladder_into;
use funnel_sos::SosSettings;
use funnel_synth::shell::{certify_shell_claim, ShellClaim};
use funnel_synth::SynthesisSpec;
use std::path::PathBuf;

/// Arguments of `funnel dwell`.
#[derive(Args)]
pub(crate) struct DwellArgs {
    /// The generator file (funnelgen.generator/1); the shells are added to its certificate in
    /// place unless `-o` is given.
    pub generator: PathBuf,
    /// The shell's inner level `c ∈ (0, 1)`, a fraction of β (repeat for several shells).
    #[arg(long, num_args = 1, required_unless_present_any = ["lowest", "into"])]
    pub level: Vec<f64>,
    /// Find the lowest level with a certificate for the box by bisection (to within 1/64) and
    /// add that shell (instead of --level).
    #[arg(long, conflicts_with = "level")]
    pub lowest: bool,
    /// Certify the ladder of shells that a switch from this generator into GEN.json needs
    /// (repeat for several): levels from 0.95 down to just below the level from which this
    /// funnel fits inside GEN's (at GEN's best clock, for the reference at the box's centre),
    /// geometrically spaced (see --rungs).
    #[arg(long, value_name = "GEN.json")]
    pub into: Vec<PathBuf>,
    /// With --into: the number of shells in the ladder.
    #[arg(long, default_value_t = 12, requires = "into")]
    pub rungs: usize,
    /// The references the shell holds for, as VAR=LO:HI over reference variables (repeatable;
    /// variables not named keep the generator's region), e.g. theta_r=-0.35:0.35.
    #[arg(long = "box", value_name = "VAR=LO:HI")]
    pub bounds: Vec<String>,
    /// Where `V̂` does not decrease on a shell, certify a bound on its growth instead
    /// (`dV̂/dt ≤ g·β`, g ≥ 0): a short stretch from a low level then ends at a known level.
    #[arg(long, conflicts_with = "lowest")]
    pub growth: bool,
    /// Write the generator with its shells here instead of in place.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The most shells one `funnel dwell --into` certifies.
const MAX_RUNGS: usize = 100;

/// Runs `funnel dwell`; true if every level was certified.
pub(crate) fn run(a: &DwellArgs) -> Result<bool> {
    let out = a.output.clone().unwrap_or_else(|| a.generator.clone());
    // The generators of --into are read, never written: an output onto one would replace it.
    let mut inputs: Vec<&std::path::Path> = a.into.iter().map(|p| p.as_path()).collect();
    if a.output.is_some() {
        inputs.push(a.generator.as_path());
    }
    crate::args::check_output(&out, &inputs)?;
    let mut g = FunnelGenerator::load(&a.generator)?;
    let system = g.system().context("the generator's system")?;
    let spec = SynthesisSpec::from_system(&system).context("the [synthesis] table of the generator's spec")?;
    let mut bx = NamedBox::new();
    crate::args::apply_bounds(&mut bx, &a.bounds)?;
    if !g.certificate.is_certified() {
        bail!("the generator is not certified; a shell of an uncertified funnel proves nothing");
    }
    let mut all = true;
    let mut levels = a.level.clone();
    if !a.into.is_empty() {
        let others = a.into.iter().map(|p| FunnelGenerator::load(p)).collect::<funnel_core::Result<Vec<_>>>()?;
        if !(1..=MAX_RUNGS).contains(&a.rungs) {
            anyhow::bail!(
                "--rungs {} must be between 1 and MAX_RUNGS = {MAX_RUNGS} (each rung is an SOS solve)",
                a.rungs
            );
        }
        let into = ladder_into(&g, &others, &bx, a.rungs)?;
        let named = |i: usize| a.into[i].display().to_string();
        match into.levels.is_empty() {
            true => outln!(
                "this funnel fits whole inside {} (switch level 1 at clock {:.3}): no shell needed",
                named(into.worst),
                into.switch.t_b
            ),
            false => outln!(
                "the switch into {} needs V̂/β ≤ {:.4} (at its clock {:.3}): {} shells from {} down to {:.4}",
                named(into.worst),
                into.switch.level,
                into.switch.t_b,
                into.levels.len(),
                into.levels[0],
                into.levels[into.levels.len() - 1]
            ),
        }
        levels.extend(into.levels);
    }
    if a.lowest {
        match funnel_synth::shell::lowest_level(&system, &spec, &g, &bx, 6, &SosSettings::default())? {
            Some(r) => levels.push(r.shell.as_ref().map_or(1.0, |s| s.level)),
            None => {
                outln!("no level in (0, 1) gets a certificate for this box (tried down from 1/2 by bisection)");
                all = false;
            }
        }
    }
    for &level in &levels {
        let claim = if a.growth { ShellClaim::DecreaseOrGrowth } else { ShellClaim::Decrease };
        let r = certify_shell_claim(&system, &spec, &g, level, &bx, claim, &SosSettings::default())
            .with_context(|| format!("the shell at level {level}"))?;
        match r.shell {
            Some(s) => {
                outln!(
                    "level {level:.4}: {} on {level:.4} ≤ V̂/β ≤ 1 (check {}, {} constraints, {:.2} s); {}",
                    shell_rate_text(&s),
                    match s.check {
                        funnel_core::generator::SosCheckLevel::Rigorous => "rigorous",
                        funnel_core::generator::SosCheckLevel::FloatingPoint => "floating-point",
                    },
                    s.sos_margins.len(),
                    r.time.as_secs_f64(),
                    shell_dwell_text(&s)
                );
                g.add_shell(s)?;
            }
            None => {
                all = false;
                outln!("level {level:.4}: no certificate: {}", r.reason);
            }
        }
    }
    g.validate()?;
    g.save(&out).with_context(|| format!("writing {}", out.display()))?;
    outln!("wrote {} ({} shells)", out.display(), g.certificate.shells.len());
    Ok(all)
}

/// The claim of a shell: `dV̂/dt ≤ −r·β` for a decrease, `dV̂/dt ≤ +g·β (a growth bound)`.
pub(crate) fn shell_rate_text(s: &funnel_core::ShellRate) -> String {
    if s.is_decrease() {
        format!("dV̂/dt ≤ −{:.4e}·β", s.rate)
    } else {
        format!("dV̂/dt ≤ +{:.4e}·β (a growth bound)", -s.rate)
    }
}

/// The dwell a shell gives from the funnel's boundary, or why it gives none.
pub(crate) fn shell_dwell_text(s: &funnel_core::ShellRate) -> String {
    if s.is_decrease() {
        format!("dwell from the boundary {:.3} s", s.dwell_time(1.0))
    } else {
        format!("no dwell: from level {} the level rises by at most {:.4} per second", s.level, -s.rate)
    }
}
