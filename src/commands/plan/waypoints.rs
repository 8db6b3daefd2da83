//! `funnel plan`'s report of waypoint chaining (a scene with `waypoints`): one leg per pair of
//! consecutive waypoints, each under the generator, clock and path whose funnel fits best into
//! the next leg's (`funnel_rrt::planner::waypoints`).

use super::args::PlanArgs;
use super::output::{write_outputs, EXIT_NOT_CERTIFIED, EXIT_NO_PLAN};
use anyhow::{bail, Result};
use funnel_rrt::SceneOutcome;
use std::process::ExitCode;

/// Refuses the other planners' flags for a scene with waypoints.
pub(crate) fn refuse_rrt_flags(a: &PlanArgs) -> Result<()> {
    if a.runs.is_some() || a.check_trials > 0 || a.sequence.is_some() {
        bail!(
            "--runs, --check-trials and --sequence are for the RRT and trajectory optimisation; for a scene with waypoints, plan with -o and then run `funnel check-plan PLAN --trials N`"
        );
    }
    Ok(())
}

/// Reports waypoint chaining's outcome and writes the plan's files.
pub(crate) fn report(a: &PlanArgs, outcome: &SceneOutcome) -> Result<ExitCode> {
    let SceneOutcome::Waypoints { outcome, failure } = outcome else {
        bail!("waypoint chaining reported another planner's outcome")
    };
    let Some(out) = outcome else {
        let why = failure.clone().unwrap_or_default();
        if a.json {
            outln!("{}", serde_json::json!({"success": false, "certified": false, "reason": why}));
        } else {
            outln!("waypoints `{}`: NO PLAN: {why}", a.scene.display());
        }
        return Ok(ExitCode::from(EXIT_NO_PLAN));
    };
    let name =
        |g: usize| a.generators[g].file_stem().map_or_else(|| g.to_string(), |s| s.to_string_lossy().into_owned());
    if a.json {
        let json = serde_json::json!({
            "success": true,
            "certified": out.certified,
            "problems": out.problems,
            "entry_level": out.entry_level,
            "duration": out.plan.duration,
            "planning_ms": out.plan.stats.planning_ms,
            "legs_evaluated": out.expansions,
            "legs": out.legs.iter().map(|l| serde_json::json!({
                "generator": l.generator, "clock0": l.clock0, "duration": l.duration,
                "entry_level": l.entry_level, "path": l.path,
            })).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        outln!(
            "waypoints `{}`: {} legs, {:.2} s, found in {:.1} ms ({} legs evaluated)",
            a.scene.display(),
            out.legs.len(),
            out.plan.duration,
            out.plan.stats.planning_ms,
            out.expansions
        );
        for (i, l) in out.legs.iter().enumerate() {
            outln!(
                "  leg {i}: {} from clock {:.3} for {:.3} s along {}; entry level {:.4}",
                name(l.generator),
                l.clock0,
                l.duration,
                l.path,
                l.entry_level
            );
        }
        for p in &out.problems {
            outln!("  problem: {p}");
        }
        outln!(
            "  certified         {}",
            if out.certified { "yes" } else { "NO (see the problems above, or a generator is not certified)" }
        );
    }
    write_outputs(a, &out.plan, Vec::new(), Vec::new())?;
    Ok(if out.certified { ExitCode::SUCCESS } else { ExitCode::from(EXIT_NOT_CERTIFIED) })
}
