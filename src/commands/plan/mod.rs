//! `funnel plan`: a scene and generators in, a plan out, through the library's one planning
//! entry point (`funnel_rrt::ScenePlanner`), which chooses the planner from the scene — the
//! funnel-tree RRT for a scene in the position plane or in space (a workspace of six numbers),
//! waypoint chaining for a scene with `waypoints`, trajectory optimisation for a scene with
//! `coords`. One report per planner.
//!
//! Exit codes: 0 a plan was found (every run, with `--runs`) and is certified; 5 no plan within
//! the limits (the summary is printed all the same); 4 a plan that is not certified, or
//! `--check-trials` found a failing plan; 1 bad input.

mod args;
mod output;
mod rrt;
mod trajopt;
mod waypoints;

pub(crate) use args::PlanArgs;
pub(crate) use output::{quantile, PlanFiles};

use anyhow::{Context, Result};
use funnel_core::FunnelGenerator;
use funnel_rrt::planner::waypoints::WaypointOptions;
use funnel_rrt::{AnyScene, PlannerKind, SceneOptions, ScenePlanner, TrajoptOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// The library's options from the command line's.
fn scene_options(a: &PlanArgs) -> SceneOptions {
    SceneOptions {
        rrt: rrt::options(a, a.seed, a.svg.is_some() || a.mcap.is_some()),
        waypoints: WaypointOptions {
            max_dt: a.dt,
            allow_uncertified: a.allow_uncertified,
            ..WaypointOptions::default()
        },
        trajopt: TrajoptOptions { dt: a.dt, steps: a.steps, ..TrajoptOptions::default() },
        sequence: a.sequence.clone(),
        allow_uncertified: a.allow_uncertified,
        ..SceneOptions::default()
    }
}

/// Runs `funnel plan`.
pub(crate) fn run(a: &PlanArgs) -> Result<ExitCode> {
    // Every output is checked before planning and checking: a folder that cannot be written
    // or an output that is one of the inputs is refused before any work.
    let mut inputs: Vec<&std::path::Path> = vec![a.scene.as_path()];
    inputs.extend(a.generators.iter().map(PathBuf::as_path));
    let outputs: Vec<&std::path::Path> =
        [&a.output, &a.svg, &a.mcap].into_iter().flatten().map(PathBuf::as_path).collect();
    crate::args::check_outputs(&outputs, &inputs)?;
    let text = std::fs::read_to_string(&a.scene).with_context(|| format!("reading {}", a.scene.display()))?;
    let scene = AnyScene::from_json(&text).with_context(|| a.scene.display().to_string())?;
    let kind = PlannerKind::for_any(&scene);
    match kind {
        PlannerKind::Rrt => {}
        PlannerKind::Waypoints => waypoints::refuse_rrt_flags(a)?,
        PlannerKind::Trajopt => trajopt::refuse_rrt_flags(a)?,
    }
    let gens = a.generators.iter().map(|p| FunnelGenerator::load(p)).collect::<funnel_core::Result<Vec<_>>>()?;
    let opts = scene_options(a);
    let planner = ScenePlanner::new(scene, gens, &opts).with_context(|| match kind {
        PlannerKind::Rrt => "the planning problem",
        PlannerKind::Waypoints => "the waypoint problem",
        PlannerKind::Trajopt => "the trajectory-optimisation problem",
    })?;
    if let Some(problem) = planner.spatial_problem() {
        return match a.runs {
            Some(n) => rrt::run_many(a, problem, n),
            None => rrt::run_one(a, problem),
        };
    }
    match (planner.rrt_problem(), planner.trajopt_problem()) {
        (Some(problem), _) => match a.runs {
            Some(n) => rrt::run_many(a, problem, n),
            None => rrt::run_one(a, problem),
        },
        (None, Some(problem)) => trajopt::report(a, problem, &planner.plan(&opts)?),
        (None, None) => waypoints::report(a, &planner.plan(&opts)?),
    }
}
