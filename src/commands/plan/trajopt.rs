//! `funnel plan`'s report of trajectory optimisation (a scene in state coordinates, `coords`,
//! e.g. `["t", "theta"]`): one QP per schedule, with a search over switch steps and, without
//! `--sequence`, over sequences (`funnel_rrt::planner::trajopt`).

use super::args::PlanArgs;
use super::output::{write_outputs, EXIT_NOT_CERTIFIED, EXIT_NO_PLAN};
use anyhow::{bail, Result};
use funnel_rrt::{SceneOutcome, TrajoptProblem};
use std::process::ExitCode;

/// Refuses the RRT's flags for a scene in state coordinates.
pub(crate) fn refuse_rrt_flags(a: &PlanArgs) -> Result<()> {
    if a.runs.is_some() || a.check_trials > 0 {
        bail!(
            "--runs and --check-trials are for the RRT; for a scene with `coords`, plan with -o and then run `funnel check-plan PLAN --trials N`"
        );
    }
    Ok(())
}

/// Reports trajectory optimisation's outcome and writes the plan's files.
pub(crate) fn report(a: &PlanArgs, problem: &TrajoptProblem, outcome: &SceneOutcome) -> Result<ExitCode> {
    let SceneOutcome::Trajopt(search) = outcome else {
        bail!("trajectory optimisation reported another planner's outcome")
    };
    let json = serde_json::json!({
        "success": search.best.is_some(),
        "certified": search.best.as_ref().is_some_and(|b| b.certified),
        "schedules": search.schedules,
        "qps": search.qps,
        "wall_ms": search.wall_ms,
        "sequences": search.sequences.iter().map(|(s, ok)| serde_json::json!({"sequence": s, "feasible": ok})).collect::<Vec<_>>(),
        "best": search.best.as_ref().map(|b| serde_json::json!({
            "sequence": b.schedule.sequence,
            "switch_steps": b.schedule.switch_steps,
            "cost": b.cost,
            "solve_time_ms": b.solve_time * 1e3,
            "joints": b.joints.iter().map(|j| serde_json::json!({
                "step": j.step, "time": j.time, "from": j.from, "to": j.to,
                "inclusion_ratio": j.inclusion_ratio, "level_before": j.level_before,
                "level_after": j.level_after, "passes": j.can_switch,
            })).collect::<Vec<_>>(),
        })),
    });
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        outln!(
            "trajectory optimisation `{}`: {} steps of {} s, {} generators",
            a.scene.display(),
            problem.n_steps,
            problem.h,
            problem.generators.len()
        );
        for (s, ok) in &search.sequences {
            outln!("  sequence {s:?}: {}", if *ok { "feasible" } else { "infeasible" });
        }
        outln!("  {} schedules, {} QPs, {:.1} ms", search.schedules, search.qps, search.wall_ms);
        match &search.best {
            None => outln!("  NO PLAN: no schedule is feasible"),
            Some(b) => {
                outln!(
                    "  best: sequence {:?}, switch steps {:?}, effort {:.4}, QP {:.2} ms",
                    b.schedule.sequence,
                    b.schedule.switch_steps,
                    b.cost.unwrap_or(f64::NAN),
                    b.solve_time * 1e3
                );
                for j in &b.joints {
                    outln!(
                        "  joint t = {:.2} s: {} → {}, level {:.4} → {:.4} (inclusion ratio {:.3}): {}",
                        j.time,
                        j.from,
                        j.to,
                        j.level_before,
                        j.level_after,
                        j.inclusion_ratio,
                        if j.can_switch { "sound" } else { "FAILS" }
                    );
                }
                outln!(
                    "  certified         {}",
                    if b.certified { "yes" } else { "NO (a joint fails the switching rule)" }
                );
            }
        }
    }
    let Some(best) = &search.best else { return Ok(ExitCode::from(EXIT_NO_PLAN)) };
    if let Some(p) = &best.plan {
        write_outputs(a, p, Vec::new(), Vec::new())?;
    }
    Ok(if best.certified { ExitCode::SUCCESS } else { ExitCode::from(EXIT_NOT_CERTIFIED) })
}
