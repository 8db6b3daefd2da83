//! `funnel plan`: the funnel-tree RRT on a scene with one or more generators (a scene with
//! `coords` goes to trajectory optimisation, one with `waypoints` to the waypoint planner).
//!
//! Exit codes: 0 a plan was found (every run, with `--runs`); 5 no plan within the limits (the
//! summary is printed all the same); 4 `--check-trials` found a failing plan; 1 bad input.

use super::check_plan::print_check;
use anyhow::{bail, Context, Result};
use clap::Args;
use funnel_core::FunnelGenerator;
use funnel_rrt::export::{mcap::write_mcap, svg::write_svg, PlanView};
use funnel_rrt::{check_plan, plan, CheckOptions, PlanOutcome, PlannerOptions, Problem, ProblemOptions, Scene};
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit code when no plan was found within the limits.
pub const EXIT_NO_PLAN: u8 = 5;

/// Arguments of `funnel plan`.
#[derive(Args)]
pub struct PlanArgs {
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

fn problem(a: &PlanArgs) -> Result<Problem> {
    let text = std::fs::read_to_string(&a.scene).with_context(|| format!("reading {}", a.scene.display()))?;
    let scene = Scene::from_json(&text).with_context(|| a.scene.display().to_string())?;
    let gens = a.generators.iter().map(|p| FunnelGenerator::load(p)).collect::<funnel_core::Result<Vec<_>>>()?;
    Ok(Problem::new(scene, gens, ProblemOptions { allow_uncertified: a.allow_uncertified })?)
}

fn options(a: &PlanArgs, seed: u64, record_tree: bool) -> PlannerOptions {
    PlannerOptions {
        seed,
        time_limit: a.time_limit,
        shortcut: !a.no_shortcut,
        record_tree,
        cruise_speed: a.cruise_speed,
        ..PlannerOptions::default()
    }
}

/// Runs `funnel plan`.
pub fn run(a: &PlanArgs) -> Result<ExitCode> {
    // Every output is checked before planning and checking: a folder that cannot be written
    // or an output that is one of the inputs is refused before any work.
    let mut inputs: Vec<&std::path::Path> = vec![a.scene.as_path()];
    inputs.extend(a.generators.iter().map(PathBuf::as_path));
    for out in [&a.output, &a.svg, &a.mcap].into_iter().flatten() {
        crate::args::check_output(out, &inputs)?;
    }
    let text = std::fs::read_to_string(&a.scene).with_context(|| format!("reading {}", a.scene.display()))?;
    let scene = Scene::from_json(&text).with_context(|| a.scene.display().to_string())?;
    if scene.coords.is_some() {
        return super::plan_trajopt::run(a, scene);
    }
    if !scene.waypoints.is_empty() {
        return super::plan_waypoints::run(a, scene);
    }
    let problem = problem(a)?;
    match a.runs {
        Some(n) => run_many(a, &problem, n),
        None => run_one(a, &problem),
    }
}

fn summary_json(o: &PlanOutcome) -> serde_json::Value {
    serde_json::json!({
        "success": o.plan.is_some(),
        "seed": o.stats.seed,
        "planning_ms": o.stats.planning_ms,
        "nodes": o.stats.nodes,
        "iterations": o.stats.iterations,
        "collision_checks": o.stats.collision_checks,
        "duration_s": o.plan.as_ref().map(|p| p.duration),
        "duration_before_shortcut_s": o.plan.as_ref().map(|_| o.stats.duration_before_shortcut),
        "segments": o.plan.as_ref().map(|p| p.segments.len()),
        "failure": o.failure,
    })
}

/// Writes what `a` asks for of plan `p` — the plan file (`-o`), the SVG and the MCAP, with the
/// planner's `tree` and closed-loop `runs` drawn — and says so unless `--json`. Every planner
/// behind `funnel plan` ends here.
pub(crate) fn write_outputs(
    a: &PlanArgs,
    p: &funnel_rrt::Plan,
    tree: Vec<Vec<[f64; 2]>>,
    runs: Vec<Vec<(f64, [f64; 2])>>,
) -> Result<()> {
    if let Some(out) = &a.output {
        p.save(out)?;
        if !a.json {
            outln!("wrote {}", out.display());
        }
    }
    if a.svg.is_some() || a.mcap.is_some() {
        let mut view = PlanView::of(p)?;
        view.tree = tree;
        view.runs = runs;
        if let Some(svg) = &a.svg {
            write_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
            if !a.json {
                outln!("wrote {}", svg.display());
            }
        }
        if let Some(m) = &a.mcap {
            write_mcap(&view, m)?;
            if !a.json {
                outln!("wrote {}", m.display());
            }
        }
    }
    Ok(())
}

fn run_one(a: &PlanArgs, problem: &Problem) -> Result<ExitCode> {
    let want_picture = a.svg.is_some() || a.mcap.is_some();
    let o = plan(problem, &options(a, a.seed, want_picture))?;
    let mut json = summary_json(&o);
    if !a.json {
        outln!("plan `{}`: {}", a.scene.display(), if o.plan.is_some() { "found" } else { "NOT FOUND" });
        outln!("  planning time     {:.2} ms (seed {})", o.stats.planning_ms, o.stats.seed);
        outln!("  nodes             {} ({} samples)", o.stats.nodes, o.stats.iterations);
        outln!("  collision checks  {}", o.stats.collision_checks);
        if let Some(p) = &o.plan {
            outln!(
                "  duration          {:.2} s (the RRT's path: {:.2} s)",
                p.duration,
                o.stats.duration_before_shortcut
            );
            outln!("  segments          {}", p.segments.len());
            if !problem.certified {
                outln!("  certified         NO: a generator is not certified (--allow-uncertified)");
            }
        }
        if let Some(f) = &o.failure {
            outln!("  reason            {f}");
        }
    }
    let Some(p) = &o.plan else {
        if a.json {
            outln!("{}", serde_json::to_string_pretty(&json)?);
        }
        return Ok(ExitCode::from(EXIT_NO_PLAN));
    };
    let mut passed = true;
    let mut runs = Vec::new();
    if a.check_trials > 0 {
        let r = check_plan(
            p,
            &CheckOptions { trials: a.check_trials, seed: a.seed, keep_runs: 40, ..CheckOptions::default() },
        )?;
        passed = r.passed();
        if !a.json {
            outln!();
            print_check(&r);
        }
        json["check"] = super::check_plan::report_json(&r);
        runs = r.runs;
    }
    write_outputs(a, p, o.tree.clone(), runs)?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    }
    Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(super::verify::EXIT_ESCAPES) })
}

/// The `q`-quantile of sorted values (nearest rank).
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}

fn run_many(a: &PlanArgs, problem: &Problem, n: u64) -> Result<ExitCode> {
    if n == 0 {
        bail!("--runs needs at least one run");
    }
    let mut rows = Vec::new();
    let mut all_passed = true;
    let mut checked = 0;
    for seed in 1..=n {
        let o = plan(problem, &options(a, seed, false))?;
        let mut row = serde_json::json!({
            "seed": seed, "success": o.plan.is_some(), "planning_ms": o.stats.planning_ms,
            "duration_s": o.plan.as_ref().map(|p| p.duration), "nodes": o.stats.nodes,
            "collision_checks": o.stats.collision_checks,
        });
        if let (Some(p), true) = (&o.plan, a.check_trials > 0) {
            let r = check_plan(p, &CheckOptions { trials: a.check_trials, seed, ..CheckOptions::default() })?;
            all_passed &= r.passed();
            checked += 1;
            row["check_passed"] = r.passed().into();
            row["funnel_escapes"] = r.funnel_escapes.into();
            row["collisions"] = r.collisions.into();
            row["goal_misses"] = r.goal_misses.into();
            if !r.passed() && !a.json {
                eprintln!("seed {seed}: check failed: {:?}", r.problems);
            }
        }
        if seed == 1 {
            if let (Some(out), Some(p)) = (&a.output, &o.plan) {
                p.save(out)?;
            }
        }
        rows.push((o, row));
    }
    let ok: Vec<&PlanOutcome> = rows.iter().map(|(o, _)| o).filter(|o| o.plan.is_some()).collect();
    let mut ms: Vec<f64> = ok.iter().map(|o| o.stats.planning_ms).collect();
    ms.sort_by(f64::total_cmp);
    let mut dur: Vec<f64> = ok.iter().filter_map(|o| o.plan.as_ref().map(|p| p.duration)).collect();
    dur.sort_by(f64::total_cmp);
    let summary = serde_json::json!({
        "runs": n, "successes": ok.len(),
        "planning_ms_median": quantile(&ms, 0.5), "planning_ms_p90": quantile(&ms, 0.9), "planning_ms_max": ms.last(),
        "duration_s_median": quantile(&dur, 0.5), "duration_s_max": dur.last(),
        "checked": checked, "check_trials": a.check_trials, "all_checks_passed": all_passed,
    });
    let successes = ok.len();
    if a.json {
        let runs: Vec<_> = rows.into_iter().map(|(_, r)| r).collect();
        outln!("{}", serde_json::to_string_pretty(&serde_json::json!({"runs": runs, "summary": summary}))?);
    } else {
        outln!("plan `{}`: {} runs (seeds 1..={n})", a.scene.display(), n);
        outln!("  success            {successes}/{n}");
        if ok.is_empty() {
            // No NaN medians: say that there is nothing to summarise.
            outln!("  planning time      no plan found in any run");
        } else {
            outln!(
                "  planning time      median {:.2} ms, p90 {:.2} ms, max {:.2} ms",
                quantile(&ms, 0.5),
                quantile(&ms, 0.9),
                ms.last().copied().unwrap_or(f64::NAN)
            );
            outln!(
                "  plan duration      median {:.2} s, max {:.2} s",
                quantile(&dur, 0.5),
                dur.last().copied().unwrap_or(f64::NAN)
            );
        }
        if a.check_trials > 0 {
            if checked == 0 {
                outln!("  check-plan         no plan to check");
            } else {
                outln!(
                    "  check-plan         {checked} plans × {} closed-loop runs: {}",
                    a.check_trials,
                    if all_passed { "all PASS" } else { "FAILURES" }
                );
            }
        }
    }
    Ok(if !all_passed {
        ExitCode::from(super::verify::EXIT_ESCAPES)
    } else if successes as u64 == n {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_PLAN)
    })
}
