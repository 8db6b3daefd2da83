//! `funnel demo`: the main job of the README's first command.
//!
//! 1. Synthesises the pendulum funnel generator from the built-in spec (examples/pendulum.toml),
//!    prints the summary, checks it by simulation and writes it.
//! 2. Synthesises the vehicle manoeuvring generator (examples/bicycle.toml) — or reuses the one
//!    in the output folder when it was made from the same spec and is certified — and checks it.
//! 3. Plans the reach-avoid scene (examples/scenes/reach_avoid.json) with the funnel-tree RRT,
//!    re-checks the plan with closed-loop runs of the true vehicle, and writes the plan, its SVG
//!    and its MCAP.
//! 4. A flying robot: synthesises the quadrotor's generator from its spec
//!    (examples/robots/quadrotor.toml, 6 states, problem data only), checks it, plans it through
//!    its 3D forest (examples/scenes/robots/quadrotor_forest3d.json: poles, a wall with one
//!    window, floating spheres) with the funnel-tree RRT in space, re-checks the plan with
//!    closed-loop runs, and writes the plan, its SVG (top and side views) and its MCAP.

use super::check_plan::print_check;
use super::synth::{print_summary, synthesize_with_progress};
use super::verify::check;
use anyhow::{bail, Result};
use clap::Args;
use funnel_core::{FunnelGenerator, System, VerifyOptions};
use funnel_rrt::export::{
    mcap::write_mcap, svg::write_svg, write_spatial_mcap, write_spatial_svg, PlanView, SpatialView,
};
use funnel_rrt::scene::AnyScene;
use funnel_rrt::{
    check_plan, check_spatial_plan, plan, CheckOptions, PlanStats, PlannerOptions, Problem, ProblemOptions, Scene,
};
use funnel_synth::SynthesisSpec;
use std::path::{Path, PathBuf};

/// The reach-avoid scene, embedded so that the demo runs from any folder.
const REACH_AVOID: &str = include_str!("../../examples/scenes/reach_avoid.json");
/// The quadrotor's spec and its 3D forest, embedded likewise.
const QUADROTOR: &str = include_str!("../../examples/robots/quadrotor.toml");
const FOREST3D: &str = include_str!("../../examples/scenes/robots/quadrotor_forest3d.json");

/// Arguments of `funnel demo`.
#[derive(Args)]
pub(crate) struct DemoArgs {
    /// Where to write the pendulum generator; the vehicle generator, the plan and its pictures
    /// go to the same folder.
    #[arg(short, long, default_value = "out/pendulum.json")]
    pub output: PathBuf,
    /// Monte Carlo runs of each generator's check.
    #[arg(long, default_value_t = 2000)]
    pub trials: u64,
    /// Closed-loop runs of the plan's check.
    #[arg(long, default_value_t = 200)]
    pub plan_trials: u64,
}

/// Synthesises the built-in system's generator, checks it and writes it to `path`.
fn synthesise(name: &str, path: &Path, trials: u64) -> Result<FunnelGenerator> {
    synthesise_system(&System::builtin(name)?, path, trials)
}

/// Synthesises `system`'s generator, checks it and writes it to `path`.
fn synthesise_system(system: &System, path: &Path, trials: u64) -> Result<FunnelGenerator> {
    let (system, name) = (system, system.name.as_str());
    let spec = SynthesisSpec::from_system(system)?;
    let r = synthesize_with_progress(system, &spec, false, None, None)?;
    print_summary(&r, &spec);
    let Some(mut g) = r.generator else {
        bail!("no certificate was found for `{name}`; nothing written");
    };
    outln!();
    check(&mut g, &VerifyOptions { trials, ..VerifyOptions::default() }, false)?;
    crate::args::save_generator(&g, path)?;
    outln!("\nwrote {} (certified: {})", path.display(), g.certificate.is_certified());
    Ok(g)
}

/// The vehicle generator: the one at `path` if it was made from today's built-in spec and is
/// certified and verified, else a new synthesis.
fn vehicle(path: &Path, trials: u64) -> Result<FunnelGenerator> {
    let spec = System::builtin("bicycle")?.spec.source;
    if let Ok(g) = FunnelGenerator::load(path) {
        if g.system.spec == spec && g.certificate.is_certified() && g.certificate.monte_carlo.is_some() {
            outln!("reusing {} (made from the same spec, certified and verified)", path.display());
            return Ok(g);
        }
    }
    synthesise("bicycle", path, trials)
}

/// The line that says a plan was found: the search's counts and the plan's duration.
fn print_found(stats: &PlanStats, duration: f64) {
    outln!(
        "  plan found in {:.2} ms: {} nodes, {} collision checks; duration {:.2} s (the RRT's path: {:.2} s)\n",
        stats.planning_ms,
        stats.nodes,
        stats.collision_checks,
        duration,
        stats.duration_before_shortcut
    );
}

/// Runs the demo.
pub(crate) fn run(a: &DemoArgs) -> Result<()> {
    let dir =
        a.output.parent().filter(|d| !d.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    // Every file the demo writes lives in that folder: check them before minutes of work.
    crate::args::check_output(&a.output, &[])?;
    for name in [
        "bicycle.json",
        "reach_avoid.plan.json",
        "reach_avoid.svg",
        "reach_avoid.mcap",
        "quadrotor.json",
        "quadrotor_forest3d.plan.json",
        "quadrotor_forest3d.svg",
        "quadrotor_forest3d.mcap",
    ] {
        crate::args::check_output(&dir.join(name), &[])?;
    }
    outln!("funnelgen demo 1/4: a certified funnel generator for the inverted pendulum");
    outln!("  θ̇ = ω − 0.2 sin θ, ω̇ = sin θ + u, |u| ≤ 1.15; reference θ̇_r = ω_r, ω̇_r = u_r");
    outln!("  tracking |θ − θ_r| ≤ 0.2, |ω − ω_r| ≤ 0.2; region θ_r ∈ [−0.5, 0.5], ω_r ∈ [−1, 1], u_r as large as certifiable\n");
    synthesise("pendulum", &a.output, a.trials)?;

    outln!(
        "\nfunnelgen demo 2/4: the vehicle's manoeuvring generator (kinematic bicycle, slide disturbance |d| ≤ 0.05)"
    );
    outln!("  tracking 0.3 on every error; v_r ∈ [0.5, 2.5], u_r1 ∈ [−1, 1], steering u_r2 as large as certifiable\n");
    let g = vehicle(&dir.join("bicycle.json"), a.trials)?;

    outln!("\nfunnelgen demo 3/4: the reach-avoid task: from (0, −6) to the goal around (0, 6), never stopping");
    let scene = Scene::from_json(REACH_AVOID)?;
    let problem = Problem::new(scene, vec![g], ProblemOptions::default())?;
    let o = plan(&problem, &PlannerOptions { record_tree: true, ..PlannerOptions::default() })?;
    let Some(p) = o.plan else {
        bail!("no plan was found: {}", o.failure.unwrap_or_default());
    };
    print_found(&o.stats, p.duration);
    let r = check_plan(
        &p,
        &CheckOptions {
            trials: a.plan_trials,
            keep_runs: 40,
            proof_check: Some(super::check_plan::proof_check),
            ..CheckOptions::default()
        },
    )?;
    print_check(&r);
    if !r.passed() {
        bail!("the plan failed its check; nothing written");
    }
    let plan_path = dir.join("reach_avoid.plan.json");
    let svg = dir.join("reach_avoid.svg");
    let mcap = dir.join("reach_avoid.mcap");
    p.save(&plan_path)?;
    let mut view = PlanView::of(&p)?;
    view.tree = o.tree;
    view.runs = r.runs;
    write_svg(&view, &svg)?;
    write_mcap(&view, &mcap)?;
    outln!("\nwrote {} (funnelgen.plan/1; re-check it with `funnel check-plan`)", plan_path.display());
    outln!("wrote {} (open it in a browser)", svg.display());
    outln!("wrote {} (open it in Foxglove)", mcap.display());

    outln!("\nfunnelgen demo 4/4: a flying robot — a quadrotor as a 3D double integrator with drag and gusts");
    outln!("  6 states, 3 inputs, problem data only (examples/robots/quadrotor.toml): an LMI design, split per axis\n");
    let quad = System::from_toml_str(QUADROTOR)?;
    let qg = synthesise_system(&quad, &dir.join("quadrotor.json"), a.trials)?;
    let AnyScene::Spatial(forest) = AnyScene::from_json(FOREST3D)? else {
        bail!("the embedded forest is not a 3D scene");
    };
    outln!(
        "\nits 3D forest: {} obstacles (poles, a wall with one 2 m window, floating spheres), from (2, 0, 2) to the goal box past the wall",
        forest.obstacles.len()
    );
    let problem = Problem::new(forest, vec![qg], ProblemOptions::default())?;
    let o = plan(&problem, &PlannerOptions::default())?;
    let Some(p) = o.plan else {
        bail!("no plan through the 3D forest was found: {}", o.failure.unwrap_or_default());
    };
    print_found(&o.stats, p.duration);
    let r = check_spatial_plan(
        &p,
        &CheckOptions {
            trials: a.plan_trials,
            proof_check: Some(super::check_plan::proof_check),
            ..CheckOptions::default()
        },
    )?;
    print_check(&r);
    if !r.passed() {
        bail!("the flying plan failed its check; nothing written");
    }
    let plan_path = dir.join("quadrotor_forest3d.plan.json");
    let (svg, mcap) = (dir.join("quadrotor_forest3d.svg"), dir.join("quadrotor_forest3d.mcap"));
    p.save(&plan_path)?;
    let view = SpatialView::of_plan(&p)?;
    write_spatial_svg(&view, &svg)?;
    write_spatial_mcap(&view, &mcap)?;
    outln!("\nwrote {} (funnelgen.plan/1 in 3D; re-check it with `funnel check-plan`)", plan_path.display());
    outln!("wrote {} (top and side views)", svg.display());
    outln!("wrote {} (open it in Foxglove's 3D panel: the forest, the funnel, the quadrotor moving)", mcap.display());
    Ok(())
}
