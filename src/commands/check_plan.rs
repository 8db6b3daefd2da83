//! `funnel check-plan`: re-checks a plan file on its own and simulates the true system along it,
//! in the plane or in space (the plan's scene says which), with the same report.
//!
//! Exit codes: 0 everything holds; 4 a check failed or a closed-loop run failed; 1 bad input.

use anyhow::{Context, Result};
use clap::Args;
use funnel_rrt::export::{mcap::write_mcap, svg::write_svg, PlanView};
use funnel_rrt::{check_any_plan, AnyPlan, CheckOptions, CheckReport};
use std::path::PathBuf;

/// Arguments of `funnel check-plan`.
#[derive(Args)]
pub(crate) struct CheckPlanArgs {
    /// The plan file (funnelgen.plan/1).
    pub plan: PathBuf,
    /// Closed-loop runs of the true system.
    #[arg(long, default_value_t = 200)]
    pub trials: u64,
    /// Seed of the runs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write an SVG of the plan with closed-loop runs (plans in the plane).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write an MCAP log of the plan with closed-loop runs (plans in the plane).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The report as JSON.
pub(crate) fn report_json(r: &CheckReport) -> serde_json::Value {
    serde_json::json!({
        "passed": r.passed(), "problems": r.problems, "reference_error": r.reference_error,
        "reference_drift": r.reference_drift, "proofs_checked": r.proofs_checked,
        "scene_samples": r.scene_samples, "trials": r.trials, "funnel_escapes": r.funnel_escapes,
        "collisions": r.collisions, "goal_misses": r.goal_misses, "max_level": r.max_level, "start_level": r.start_level, "seconds": r.seconds,
    })
}

/// Prints the report for a person.
pub(crate) fn print_check(r: &CheckReport) {
    outln!(
        "check-plan: the plan re-checked from its file, then {} closed-loop runs of the true system ({:.1} s)",
        r.trials,
        r.seconds
    );
    outln!("  generators        {} proofs re-checked without a solver (`funnel check`)", r.proofs_checked);
    outln!(
        "  reference drift   {:.2e} summed over the plan (largest step {:.2e}; tolerance {:e} for the whole plan)",
        r.reference_drift,
        r.reference_error,
        funnel_rrt::check::REFERENCE_TOLERANCE
    );
    outln!("  scene samples     {} funnels tested against the scene", r.scene_samples);
    if r.problems.is_empty() {
        outln!("  plan              consistent: admissible, collision-free, switching and goal hold");
    }
    for p in &r.problems {
        outln!("  PROBLEM           {p}");
    }
    outln!("  funnel escapes    {}", r.funnel_escapes);
    outln!("  collisions        {}", r.collisions);
    outln!("  goal misses       {}", r.goal_misses);
    match r.start_level {
        None => outln!("  max V/beta        {:.6}", r.max_level),
        Some(l0) => {
            outln!("  runs start on     V/beta = {l0:.6} of the first funnel and inside (the largest the switching rule accepts)");
            outln!(
                "  max V/bound       {:.6} (the level over the switching rule's level bound, at every sample)",
                r.max_level
            );
        }
    }
    outln!("  result            {}", if r.passed() { "PASS" } else { "FAIL" });
}

/// The generator check every plan's generators get: `funnel check`'s.
pub(crate) fn proof_check(g: &funnel_core::FunnelGenerator) -> std::result::Result<(), String> {
    funnel_synth::proof::check_generator(g).map(|_| ()).map_err(|e| e.to_string())
}

/// Runs `funnel check-plan`; `Ok(false)` when a check failed.
pub(crate) fn run(a: &CheckPlanArgs) -> Result<bool> {
    let outputs: Vec<&std::path::Path> = [&a.svg, &a.mcap].into_iter().flatten().map(|p| p.as_path()).collect();
    crate::args::check_outputs(&outputs, &[a.plan.as_path()])?;
    let p = AnyPlan::load(&a.plan)?;
    let keep = if a.svg.is_some() || a.mcap.is_some() { 40 } else { 0 };
    // The pictures with runs are the plane's (a report keeps a run's horizontal position only);
    // refused before the check rather than after minutes of runs.
    if keep > 0 && p.planar().is_none() {
        anyhow::bail!(
            "{}: --svg and --mcap draw plans in the plane; this plan is in space, which check-plan does not draw: check it without them",
            a.plan.display()
        );
    }
    let r = check_any_plan(
        &p,
        &CheckOptions {
            trials: a.trials,
            seed: a.seed,
            keep_runs: keep,
            proof_check: Some(proof_check),
            ..CheckOptions::default()
        },
    )?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&report_json(&r))?);
    } else {
        print_check(&r);
    }
    if let (true, Some(p)) = (keep > 0, p.planar()) {
        let mut view = PlanView::of(p)?;
        view.runs = r.runs.clone();
        if let Some(svg) = &a.svg {
            write_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
        }
        if let Some(m) = &a.mcap {
            write_mcap(&view, m)?;
        }
    }
    Ok(r.passed())
}
