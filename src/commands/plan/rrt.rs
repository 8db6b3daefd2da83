//! `funnel plan` on a scene in the position plane or in space: the funnel-tree RRT, once or for
//! the seeds `1..=N` (`--runs`), each plan optionally checked with closed-loop runs. One report
//! for both dimensions ([`Planned`] is what differs: the check and the pictures).

use super::args::PlanArgs;
use super::output::{quantile, write_outputs, write_spatial_outputs, EXIT_NOT_CERTIFIED, EXIT_NO_PLAN};
use crate::commands::check_plan::print_check;
use anyhow::{bail, Result};
use funnel_rrt::geometry::{Geometry, Planar, Spatial};
use funnel_rrt::plan::{Plan, PlanError};
use funnel_rrt::{
    check_plan, check_spatial_plan, plan, CheckOptions, CheckReport, PlanOutcome, PlannerOptions, Problem,
};
use std::process::ExitCode;

/// The check and the pictures of a plan of one dimension.
pub(crate) trait Planned: Geometry {
    /// `funnel check-plan`'s check of the plan.
    fn check_plan(p: &Plan<Self::Scene>, opts: &CheckOptions) -> Result<CheckReport, PlanError>;
    /// Writes the plan file and the pictures `a` asks for.
    fn write(
        a: &PlanArgs,
        p: &Plan<Self::Scene>,
        tree: Vec<Vec<[f64; 2]>>,
        runs: Vec<Vec<(f64, [f64; 2])>>,
    ) -> Result<()>;
}

impl Planned for Planar {
    fn check_plan(p: &Plan, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
        check_plan(p, opts)
    }
    fn write(a: &PlanArgs, p: &Plan, tree: Vec<Vec<[f64; 2]>>, runs: Vec<Vec<(f64, [f64; 2])>>) -> Result<()> {
        write_outputs(a, p, tree, runs)
    }
}

impl Planned for Spatial {
    fn check_plan(p: &Plan<Self::Scene>, opts: &CheckOptions) -> Result<CheckReport, PlanError> {
        check_spatial_plan(p, opts)
    }
    fn write(
        a: &PlanArgs,
        p: &Plan<Self::Scene>,
        _tree: Vec<Vec<[f64; 2]>>,
        _runs: Vec<Vec<(f64, [f64; 2])>>,
    ) -> Result<()> {
        // The pictures in space show the reference, the funnel and the vehicle; the tree and
        // the runs are the plane's pictures.
        write_spatial_outputs(a, p)
    }
}

pub(crate) fn options(a: &PlanArgs, seed: u64, record_tree: bool) -> PlannerOptions {
    PlannerOptions {
        seed,
        time_limit: a.time_limit,
        shortcut: !a.no_shortcut,
        record_tree,
        cruise_speed: a.cruise_speed,
        sample_spacing: a.sample_spacing.unwrap_or(PlannerOptions::default().sample_spacing),
        lead_bias: a.lead_bias,
        ..PlannerOptions::default()
    }
}

fn summary_json<S>(o: &PlanOutcome<S>) -> serde_json::Value {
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

pub(crate) fn run_one<G: Planned>(a: &PlanArgs, problem: &Problem<G>) -> Result<ExitCode> {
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
        let r = G::check_plan(
            p,
            &CheckOptions { trials: a.check_trials, seed: a.seed, keep_runs: 40, ..CheckOptions::default() },
        )?;
        passed = r.passed();
        if !a.json {
            outln!();
            print_check(&r);
        }
        json["check"] = crate::commands::check_plan::report_json(&r);
        runs = r.runs;
    }
    G::write(a, p, o.tree.clone(), runs)?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    }
    Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(EXIT_NOT_CERTIFIED) })
}

/// The most seeds one `funnel plan --runs` plans (each a whole RRT search).
const MAX_RUNS: u64 = 100_000;

pub(crate) fn run_many<G: Planned>(a: &PlanArgs, problem: &Problem<G>, n: u64) -> Result<ExitCode> {
    if n == 0 {
        bail!("--runs needs at least one run");
    }
    if n > MAX_RUNS {
        bail!("--runs {n} is more than the limit MAX_RUNS = {MAX_RUNS}: plan in batches");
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
            let r = G::check_plan(
                p,
                &CheckOptions {
                    trials: a.check_trials,
                    seed,
                    proof_check: Some(crate::commands::check_plan::proof_check),
                    ..CheckOptions::default()
                },
            )?;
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
    let ok: Vec<&PlanOutcome<G::Scene>> = rows.iter().map(|(o, _)| o).filter(|o| o.plan.is_some()).collect();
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
        ExitCode::from(EXIT_NOT_CERTIFIED)
    } else if successes as u64 == n {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_PLAN)
    })
}
