//! The arguments of `funnel reproduce`, shared by the synthesis table and the planning rows.

use clap::Args;
use std::path::PathBuf;

/// Arguments of `funnel reproduce`.
#[derive(Args)]
pub(crate) struct ReproduceArgs {
    /// Monte Carlo runs per certified generator.
    #[arg(long, default_value_t = 10_000)]
    pub trials: u64,
    /// Directory for the generator files.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Only the tasks whose name contains this text.
    #[arg(long)]
    pub only: Option<String>,
    /// The planning results instead (reach-avoid, the pendulum's evasive manoeuvre), on the
    /// generators in --out (synthesised there when missing).
    #[arg(long)]
    pub planning: bool,
    /// With --planning: leave out the funnel-library comparison (its 2079 cases take minutes).
    #[arg(long)]
    pub no_library: bool,
    /// With --planning: the library comparison on a coarse grid (6 targets × 2 speeds) instead
    /// of the paper's 2079 cases.
    #[arg(long, conflicts_with = "no_library")]
    pub coarse_library: bool,
    /// With --planning: reach-avoid seeds 1..=N.
    #[arg(long, default_value_t = 100)]
    pub seeds: u64,
}
