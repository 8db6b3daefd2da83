//! The arguments of `funnel plan`, shared by the planners' reports.

use clap::Args;
use std::path::PathBuf;

/// Arguments of `funnel plan`.
#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The scene (JSON: workspace, obstacles, start, goal).
    pub scene: PathBuf,
    /// A generator file (funnelgen.generator/1); repeat for several.
    #[arg(short, long = "generator", value_name = "GEN.json", required = true)]
    pub generators: Vec<PathBuf>,
    /// Where to write the plan (funnelgen.plan/1).
    #[arg(short, long, value_name = "PLAN.json")]
    pub output: Option<PathBuf>,
    /// Seed of the planner.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Wall-clock limit per plan, seconds.
    #[arg(long, default_value_t = 10.0)]
    pub time_limit: f64,
    /// Write an SVG picture of the plan, its funnels and the tree.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write an MCAP log (Foxglove schemas) of the plan.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Plan with the seeds 1..=N and print a table (no files are written but with -o, the first plan).
    #[arg(long, value_name = "N")]
    pub runs: Option<u64>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Check every plan found with this many closed-loop runs of the true system.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub check_trials: u64,
    /// Plan with generators whose certificate did not pass.
    #[arg(long)]
    pub allow_uncertified: bool,
    /// Keep the RRT's path as found (no shortcutting).
    #[arg(long)]
    pub no_shortcut: bool,
    /// The RRT's cruise speed: every edge ramps the reference's speed to it (default: the
    /// generator's top speed).
    #[arg(long, value_name = "V")]
    pub cruise_speed: Option<f64>,
    /// The RRT's distance between checked samples at the top speed, metres (default 0.05): the
    /// swept margin between samples is half of it.
    #[arg(long, value_name = "M")]
    pub sample_spacing: Option<f64>,
    /// The RRT's probability of a target near its geometric lead (default: 0 in the plane, 0.5
    /// in space).
    #[arg(long, value_name = "P")]
    pub lead_bias: Option<f64>,
    /// Trajectory optimisation (scenes with `coords`): the generator sequence, as indices into
    /// the -g list (e.g. 0,1,0); default: search every sequence of up to three stretches.
    #[arg(long, value_delimiter = ',', value_name = "I,J,…")]
    pub sequence: Option<Vec<usize>>,
    /// Trajectory optimisation: the time step, seconds; the waypoint planner: the largest step.
    #[arg(long, default_value_t = 0.05)]
    pub dt: f64,
    /// Trajectory optimisation: the number of steps (default: the first that ends in the
    /// goal's time range).
    #[arg(long)]
    pub steps: Option<usize>,
}
