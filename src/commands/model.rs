//! `funnel model`: the polynomial error dynamics of a system and its remainder bounds.

use crate::args::apply_bounds;
use anyhow::{Context, Result};
use clap::Args;
use funnel_core::{ErrorDynamics, NamedBox, System};

/// Arguments of `funnel model`.
#[derive(Args)]
pub(crate) struct ModelArgs {
    /// A built-in system (pendulum, bicycle, double_integrator) or the path of a TOML spec.
    pub system: String,
    /// Bounds of a reference variable, VAR=LO:HI (repeatable). Defaults come from the spec's
    /// synthesis.region_max.
    #[arg(long = "region", value_name = "VAR=LO:HI")]
    pub region: Vec<String>,
    /// Bounds of an error, named by the error (e_theta) or, for `difference`, the state (theta).
    /// Defaults come from synthesis.tracking in the spec.
    #[arg(long = "tracking", value_name = "VAR=LO:HI")]
    pub tracking: Vec<String>,
    /// Order of the Taylor models of sin and cos.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=12))]
    pub taylor_degree: u32,
    /// Print JSON: {"error_vars", "dynamics", "remainders", "frame", …}.
    #[arg(long)]
    pub json: bool,
}

/// Loads the system and builds its error dynamics over the domain the flags and spec give.
pub(crate) fn build(a: &ModelArgs) -> Result<(System, ErrorDynamics)> {
    let system = System::load(&a.system).with_context(|| format!("loading `{}`", a.system))?;
    let mut domain = system.spec.synthesis_domain()?.unwrap_or_else(NamedBox::new);
    apply_bounds(&mut domain, &a.region)?;
    apply_bounds(&mut domain, &a.tracking)?;
    let dynamics = ErrorDynamics::build(&system, &domain, a.taylor_degree)
        .with_context(|| format!("building the error dynamics of `{}`", system.name))?;
    Ok((system, dynamics))
}

/// Runs `funnel model`.
pub(crate) fn run(a: &ModelArgs) -> Result<()> {
    let (system, dynamics) = build(a)?;
    if a.json {
        let mut json = dynamics.to_json();
        json["frame"] = super::frame_text(&system).into();
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        outln!("frame: {}", super::frame_text(&system));
        out!("{dynamics}");
    }
    Ok(())
}
