//! `funnel reproduce`: every synthesis task of the paper the project reproduces (the pendulum
//! and vehicle experiments) from the specs in examples/ (embedded), each followed by the Monte
//! Carlo check, and the table docs/REPRODUCTION.md quotes. Every output path is checked before
//! the first synthesis.

use super::synth::synthesize_with_progress;
use anyhow::{Context, Result};
use funnel_core::{verify_and_record, System, VerifyOptions};
use funnel_synth::SynthesisSpec;
use std::path::PathBuf;

pub(crate) use super::reproduce_args::ReproduceArgs;

/// One experiment of the paper.
struct Task {
    name: &'static str,
    spec_file: &'static str,
    spec: &'static str,
    /// The reference variable whose certified bound is compared with the paper.
    variable: &'static str,
    paper: &'static str,
}

const TASKS: &[Task] = &[
    Task {
        name: "pendulum, θ_r ∈ [−0.5, 0.5]",
        spec_file: "examples/pendulum_cubic.toml",
        spec: include_str!("../../examples/pendulum_cubic.toml"),
        variable: "u_r",
        paper: "u_r ∈ [−0.7, 0.7]",
    },
    Task {
        name: "pendulum, θ_r ∈ [−0.9, 0.9]",
        spec_file: "examples/pendulum_theta09.toml",
        spec: include_str!("../../examples/pendulum_theta09.toml"),
        variable: "u_r",
        paper: "u_r ∈ [−0.35, 0.35]",
    },
    Task {
        name: "pendulum, θ_r ∈ [−0.5, 0.5], containing the θ_r ≤ 0.9 funnel's half-level shell",
        spec_file: "examples/pendulum_contains_theta09.toml",
        spec: include_str!("../../examples/pendulum_contains_theta09.toml"),
        variable: "u_r",
        paper: "the return funnel of the evasive manoeuvre (Fig. 4)",
    },
    Task {
        name: "pendulum, θ_r unrestricted",
        spec_file: "examples/pendulum_unrestricted.toml",
        spec: include_str!("../../examples/pendulum_unrestricted.toml"),
        variable: "u_r",
        paper: "u_r up to ±0.7 cannot be tracked",
    },
    Task {
        name: "vehicle, manoeuvring",
        spec_file: "examples/bicycle.toml",
        spec: include_str!("../../examples/bicycle.toml"),
        variable: "u_r2",
        paper: "u_r2 ∈ [−0.6, 0.6]",
    },
    Task {
        name: "vehicle, stopping (T = 1)",
        spec_file: "examples/bicycle_stopping.toml",
        spec: include_str!("../../examples/bicycle_stopping.toml"),
        variable: "",
        paper: "certified (v_r ∈ [1, 2](1 − t), u_r1 ∈ [−2, −1], u_r2 ∈ [−0.5, 0.5](1 − t))",
    },
    Task {
        name: "vehicle, stopping into which the manoeuvring funnel fits from clock 0.6 (T = 1)",
        spec_file: "examples/bicycle_stopping_uturn.toml",
        spec: include_str!("../../examples/bicycle_stopping_uturn.toml"),
        variable: "",
        paper: "the U-turn's stopping funnel, which the manoeuvring one fits (Fig. 6a)",
    },
    Task {
        name: "vehicle, accelerating (T = 1)",
        spec_file: "examples/bicycle_accelerating.toml",
        spec: include_str!("../../examples/bicycle_accelerating.toml"),
        variable: "",
        paper: "\"the analogous task\" (no numbers given)",
    },
];

/// Runs every task; returns false if a certified generator failed its check.
pub(crate) fn run(a: &ReproduceArgs) -> Result<bool> {
    if a.planning {
        return super::reproduce_planning::run(a);
    }
    let tasks: Vec<&Task> =
        TASKS.iter().filter(|t| a.only.as_ref().is_none_or(|o| t.name.contains(o.as_str()))).collect();
    for task in &tasks {
        crate::args::check_output(&output_of(a, task), &[])?;
    }
    let mut rows = Vec::new();
    let mut all_passed = true;
    for task in tasks {
        eprintln!("== {} ({})", task.name, task.spec_file);
        let system = System::from_toml_str(task.spec).with_context(|| task.spec_file.to_string())?;
        let spec = SynthesisSpec::from_system(&system).with_context(|| task.spec_file.to_string())?;
        let r = synthesize_with_progress(&system, &spec, false, None, Some(&a.out))?;
        let fmt_p = |p: Option<f64>| p.map_or_else(|| "none".to_string(), |p| format!("{p:.4}"));
        let bracket = format!("[{}, {}]", fmt_p(r.p_certified), fmt_p(r.p_failed));
        let (ours, check) = match r.generator {
            Some(mut g) => {
                let bound = r.region.as_ref().and_then(|b| b.get(task.variable));
                let ours = match (bound, r.p_certified) {
                    (Some(iv), _) => format!("{} ∈ [{:.3}, {:.3}]", task.variable, iv.lo, iv.hi),
                    (None, Some(p)) if p >= spec.p_max => "certified on the whole region".into(),
                    (None, Some(p)) => format!("certified at p = {p:.4}"),
                    (None, None) => "certified".into(),
                };
                let rep = verify_and_record(
                    &mut g,
                    &system,
                    &VerifyOptions { trials: a.trials, ..VerifyOptions::default() },
                )?;
                all_passed &= rep.passed();
                crate::args::save_generator(&g, &output_of(a, task))?;
                let check = format!(
                    "{} runs: {} funnel / {} tracking escapes",
                    rep.result.trials, rep.result.funnel_escapes, rep.result.tracking_escapes
                );
                (ours, check)
            }
            None => ("no certificate at any p".into(), "—".into()),
        };
        rows.push([
            task.name.to_string(),
            task.paper.to_string(),
            ours,
            bracket,
            r.sdps.len().to_string(),
            format!("{:.1} s", r.total_time.as_secs_f64()),
            check,
        ]);
    }
    outln!("| task | paper | ours | bracket of p | SDPs | synthesis time | verification |");
    outln!("| --- | --- | --- | --- | --- | --- | --- |");
    for row in &rows {
        outln!("| {} |", row.join(" | "));
    }
    Ok(all_passed)
}

/// Where the generator of `task` goes.
fn output_of(a: &ReproduceArgs, task: &Task) -> PathBuf {
    a.out.join(format!("{}.json", file_stem(task.spec_file)))
}

fn file_stem(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path).trim_end_matches(".toml")
}
