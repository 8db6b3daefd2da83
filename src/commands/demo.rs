//! `funnel demo`: the main job of the README's first command. For now it builds and prints
//! the pendulum's error dynamics; synthesis and verification join it as they land.

use super::model::{build, ModelArgs};
use anyhow::Result;

/// Runs the demo.
pub fn run() -> Result<()> {
    let args = ModelArgs {
        system: "pendulum".into(),
        region: vec![],
        tracking: vec![],
        taylor_degree: 3,
        json: false,
    };
    let (system, dynamics) = build(&args)?;
    println!("funnelgen demo: the error dynamics of the built-in `{}`", system.name);
    println!("(domain: the spec's [synthesis] region_max and tracking box)\n");
    print!("{dynamics}");
    Ok(())
}
