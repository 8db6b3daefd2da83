//! `funnel plan` on a scene in state coordinates (`coords`, e.g. `["t", "theta"]`): trajectory
//! optimisation for a linear reference model (`funnel_rrt::planner::trajopt`), one QP per
//! schedule, with a search over switch steps and, without `--sequence`, over sequences.

use super::plan::{PlanArgs, EXIT_NO_PLAN};
use anyhow::{bail, Context, Result};
use funnel_core::FunnelGenerator;
use funnel_rrt::{search_sequences, search_switch_times, Scene, TrajoptOptions, TrajoptProblem};
use std::process::ExitCode;

/// Exit code when the plan was found but a joint fails the switching rule (not certified).
pub const EXIT_NOT_CERTIFIED: u8 = 4;

/// Runs trajectory optimisation for `funnel plan`.
pub fn run(a: &PlanArgs, scene: Scene) -> Result<ExitCode> {
    if a.runs.is_some() || a.check_trials > 0 {
        bail!(
            "--runs and --check-trials are for the RRT; for a scene with `coords`, plan with -o and then run `funnel check-plan PLAN --trials N`"
        );
    }
    let gens = a.generators.iter().map(|p| FunnelGenerator::load(p)).collect::<funnel_core::Result<Vec<_>>>()?;
    let opts = TrajoptOptions { dt: a.dt, steps: a.steps, ..TrajoptOptions::default() };
    let problem = TrajoptProblem::new(scene, gens, &opts).context("the trajectory-optimisation problem")?;
    let search = match &a.sequence {
        Some(seq) => {
            if let Some(g) = seq.iter().find(|&&g| g >= a.generators.len()) {
                bail!("--sequence names generator {g}; there are {} (-g, counted from 0)", a.generators.len());
            }
            search_switch_times(&problem, seq, &opts)
        }
        None => search_sequences(&problem, 3, &opts)?,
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
        super::plan::write_outputs(a, p, Vec::new(), Vec::new())?;
    }
    Ok(if best.certified { ExitCode::SUCCESS } else { ExitCode::from(EXIT_NOT_CERTIFIED) })
}
