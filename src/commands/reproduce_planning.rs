//! `funnel reproduce --planning`: the paper's planning results that the project reproduces,
//! on the generators `funnel reproduce` synthesises (synthesised here when their files are
//! missing from the output folder), and the table docs/REPRODUCTION.md quotes:
//!
//! * reach-avoid with the funnel-tree RRT and the vehicle manoeuvring generator: 100 seeds
//!   (`--seeds`),
//!   every plan re-checked with closed-loop runs;
//! * the pendulum's evasive manoeuvre by trajectory optimisation: each generator alone, the
//!   sequence A → B → A with the shells that make switching back sound (a ladder of shells for
//!   each switch, certified here by `funnel_synth::shell` as `funnel dwell --into`
//!   does), re-checked with closed-loop runs;
//! * the U-turn by waypoints with backward chaining, accelerating → manoeuvring → stopping
//!   (the accelerating generator's growth bound certified here when its file has none), and the
//!   reach-avoid scene with waypoints, each re-checked with closed-loop runs;

use super::plan::PlanFiles;
use super::reproduce_args::ReproduceArgs;
use super::synth::synthesize_with_progress;
use anyhow::{bail, Context, Result};
use funnel_core::{FunnelGenerator, NamedBox, System};
use funnel_rrt::planner::waypoints::{plan_waypoints, WaypointOptions};
use funnel_rrt::{
    check_plan, search_switch_times, CheckOptions, PlannerOptions, Problem, ProblemOptions, Scene, TrajoptOptions,
    TrajoptProblem,
};
use funnel_sos::SosSettings;
use funnel_synth::shell::{certify_shell, certify_shell_claim, ShellClaim};
use funnel_synth::SynthesisSpec;
use std::path::PathBuf;
use std::time::Instant;

const REACH_AVOID: &str = include_str!("../../examples/scenes/reach_avoid.json");
const EVASIVE: &str = include_str!("../../examples/scenes/pendulum_evasive.json");
const UTURN: &str = include_str!("../../examples/scenes/uturn.json");
const REACH_AVOID_WAYPOINTS: &str = include_str!("../../examples/scenes/reach_avoid_waypoints.json");

/// The level of the accelerating generator's growth bound (tests/fixtures/README.md).
const GROWTH_LEVEL: f64 = 0.05;

/// The pendulum generators and the half-width of the `θ_r` box their shells hold for: the
/// return to A (θ_r ≤ 0.5) happens near the upright, so B's shells need only a small box. A is
/// synthesised to contain B's half-level shell (`examples/pendulum_contains_theta09.toml`), so
/// B is synthesised first.
const PENDULUMS: [(&str, f64); 2] = [("pendulum_contains_theta09", 0.05), ("pendulum_theta09", 0.1)];
/// Shells per ladder (`funnel dwell --into --rungs`).
const RUNGS: usize = 12;

/// The generator `stem` of `funnel reproduce` from its folder, synthesised (and saved) when
/// missing. Only certified generators are used.
fn generator(a: &ReproduceArgs, stem: &str, spec_text: &str) -> Result<FunnelGenerator> {
    let path = a.out.join(format!("{stem}.json"));
    if path.exists() {
        let g = FunnelGenerator::load(&path)?;
        if !g.certificate.is_certified() {
            bail!("{} is not certified; run `funnel reproduce` again", path.display());
        }
        return Ok(g);
    }
    crate::args::check_output(&path, &[])?;
    eprintln!("== synthesising {stem} (not in {})", a.out.display());
    let system = System::from_toml_str(spec_text)?;
    let spec = SynthesisSpec::from_system(&system)?;
    let r = synthesize_with_progress(&system, &spec, false, None, Some(&a.out))?;
    let g = r.generator.with_context(|| format!("{stem}: no certificate"))?;
    crate::args::save_generator(&g, &path)?;
    Ok(g)
}

/// The rows that write a plan, by the stem of their files in --out.
const PLAN_ROWS: [&str; 4] = ["reach_avoid", "pendulum_evasive", "uturn", "reach_avoid_waypoints"];

/// The plan file, SVG and MCAP of the row `stem` in --out.
fn row_files(a: &ReproduceArgs, stem: &str) -> [PathBuf; 3] {
    ["plan.json", "svg", "mcap"].map(|ext| a.out.join(format!("{stem}.{ext}")))
}

/// Writes the row's plan and pictures (with closed-loop `runs` drawn); returns what the table
/// says about them.
fn write_row(
    a: &ReproduceArgs,
    stem: &str,
    plan: &funnel_rrt::Plan,
    tree: Vec<Vec<[f64; 2]>>,
    runs: Vec<Vec<(f64, [f64; 2])>>,
) -> Result<String> {
    let [p, svg, mcap] = row_files(a, stem);
    PlanFiles { plan: Some(&p), svg: Some(&svg), mcap: Some(&mcap) }.write(plan, tree, runs)?;
    Ok(format!("; files {} (.svg, .mcap)", p.display()))
}

/// `check-plan`'s options for a row: `trials` closed-loop runs, some kept for the pictures, and
/// (with `prove`) every generator's proof re-checked, as `funnel check-plan` does.
fn check_options(trials: u64, seed: u64, prove: bool) -> CheckOptions {
    CheckOptions {
        trials,
        seed,
        keep_runs: 40,
        proof_check: prove.then_some(super::check_plan::proof_check as fn(&FunnelGenerator) -> _),
        ..CheckOptions::default()
    }
}

/// The planning rows; returns false if a plan that should pass its check did not.
pub(crate) fn run(a: &ReproduceArgs) -> Result<bool> {
    let mut rows: Vec<[String; 3]> = Vec::new();
    let mut all = true;
    let trials = a.trials;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    for stem in PLAN_ROWS {
        for f in row_files(a, stem) {
            crate::args::check_output(&f, &[])?;
        }
    }

    // Reach-avoid, 100 seeds.
    let bicycle = generator(a, "bicycle", include_str!("../../examples/bicycle.toml"))?;
    let problem = Problem::new(Scene::from_json(REACH_AVOID)?, vec![bicycle.clone()], ProblemOptions::default())?;
    let (mut found, mut passed, mut ms, mut dur) = (0, 0, Vec::new(), Vec::new());
    let check_trials = 200;
    let started = Instant::now();
    if a.seeds == 0 {
        bail!("--seeds needs at least one seed");
    }
    let mut files = String::from("; no plan file (seed 1 found none)");
    for seed in 1..=a.seeds {
        let o = funnel_rrt::plan(&problem, &PlannerOptions { seed, ..PlannerOptions::default() })?;
        ms.push(o.stats.planning_ms);
        if let Some(p) = &o.plan {
            found += 1;
            dur.push(p.duration);
            // The generator's proof is the same for every seed: re-checked with the first plan.
            let r = check_plan(p, &check_options(check_trials, seed, found == 1))?;
            passed += r.passed() as u32;
            if seed == 1 {
                files = format!("{} (seed 1)", write_row(a, "reach_avoid", p, o.tree.clone(), r.runs.clone())?);
            }
        }
    }
    all &= u64::from(passed) == a.seeds;
    ms.sort_by(f64::total_cmp);
    dur.sort_by(f64::total_cmp);
    let q = super::plan::quantile;
    rows.push([
        format!("reach-avoid, funnel-tree RRT (examples/scenes/reach_avoid.json), {} seeds", a.seeds),
        "\"less than 10 s in MATLAB in all of 10 runs\"".into(),
        format!(
            "{found}/{n} found, planning median {:.2} ms, p90 {:.2} ms; duration median {:.2} s; {passed}/{n} pass check-plan ({check_trials} runs each); {:.1} s in all{files}",
            q(&ms, 0.5),
            q(&ms, 0.9),
            q(&dur, 0.5),
            started.elapsed().as_secs_f64(),
            n = a.seeds
        ),
    ]);

    // The evasive manoeuvre.
    // Each generator gets the ladder of shells that its switch into the other needs (as
    // `funnel dwell --into` makes it): the levels follow from the two funnels' shapes.
    let theta09 = generator(a, PENDULUMS[1].0, include_str!("../../examples/pendulum_theta09.toml"))?;
    let theta05 = generator(a, PENDULUMS[0].0, include_str!("../../examples/pendulum_contains_theta09.toml"))?;
    let mut pendulums = vec![theta05, theta09];
    let bare = pendulums.clone();
    for (i, (stem, half)) in PENDULUMS.into_iter().enumerate() {
        let g = &mut pendulums[i];
        let system = g.system()?;
        let spec = SynthesisSpec::from_system(&system)?;
        let bx = NamedBox::new().with("theta_r", -half, half)?;
        let into = funnel_rrt::shell_ladder::ladder_into(g, std::slice::from_ref(&bare[1 - i]), &bx, RUNGS)?;
        for &level in &into.levels {
            let r = certify_shell(&system, &spec, g, level, &bx, &SosSettings::default())?;
            match r.shell {
                Some(s) => g.add_shell(s)?,
                None => eprintln!("{stem}: no shell at level {level:.4}: {}", r.reason),
            }
        }
    }
    let shells: Vec<String> = pendulums.iter().map(|g| g.certificate.shells.len().to_string()).collect();
    let opts = TrajoptOptions::default();
    let problem = TrajoptProblem::new(Scene::from_json(EVASIVE)?, pendulums, &opts)?;
    // Each generator alone, reported: the paper's point is that neither suffices. With the
    // committed generators both are infeasible (tests/cli_reproduce_planning.rs); the θ_r ≤ 0.9
    // generator synthesised today holds the goal alone (docs/REPRODUCTION.md), so the row's
    // pass is the sequence's certificate and check, not the single generators' failure.
    let mut alone = Vec::new();
    for g in 0..2 {
        let r = problem.solve(&funnel_rrt::Schedule { sequence: vec![g], switch_steps: vec![] }, &opts);
        alone.push(format!("{:?}", r.status));
    }
    let s = search_switch_times(&problem, &[0, 1, 0], &opts);
    let ours = match &s.best {
        None => {
            all = false;
            "A → B → A infeasible".to_string()
        }
        Some(b) => {
            let plan = b.plan.as_ref().expect("solved");
            let r = check_plan(plan, &check_options(trials, 1, true))?;
            all &= b.certified && r.passed();
            let files = write_row(a, "pendulum_evasive", plan, Vec::new(), r.runs.clone())?;
            let joints: Vec<String> = b
                .joints
                .iter()
                .map(|j| {
                    format!(
                        "{:.3} → {:.3} ({})",
                        j.level_before,
                        j.level_after,
                        if j.can_switch { "sound" } else { "FAILS" }
                    )
                })
                .collect();
            format!(
                "A alone {}, B alone {}; A → B → A solved (switch steps {:?}, QP {:.1} ms, search {:.2} s), levels at the joints {}; certified {}; check-plan {} ({} runs: {} above the level bound, {} collisions, {} goal misses){files}",
                alone[0],
                alone[1],
                b.schedule.switch_steps,
                b.solve_time * 1e3,
                s.wall_ms * 1e-3,
                joints.join(", "),
                if b.certified { "yes" } else { "NO" },
                if r.passed() { "PASS" } else { "FAIL" },
                r.trials,
                r.funnel_escapes,
                r.collisions,
                r.goal_misses
            )
        }
    };
    rows.push([
        format!("pendulum evasive manoeuvre, trajectory optimisation (examples/scenes/pendulum_evasive.json; {} + {} shells)", shells[0], shells[1]),
        "θ_r ≤ 0.9 funnel for the excursion, θ_r ≤ 0.5 for the return (Fig. 4)".into(),
        ours,
    ]);
    // Waypoints with backward chaining: the U-turn, then reach-avoid with waypoints.
    let mut accelerating =
        generator(a, "bicycle_accelerating", include_str!("../../examples/bicycle_accelerating.toml"))?;
    if accelerating.certificate.shells.is_empty() {
        let system = accelerating.system()?;
        let spec = SynthesisSpec::from_system(&system)?;
        let r = certify_shell_claim(
            &system,
            &spec,
            &accelerating,
            GROWTH_LEVEL,
            &NamedBox::new(),
            ShellClaim::DecreaseOrGrowth,
            &SosSettings::default(),
        )?;
        match r.shell {
            Some(sh) => accelerating.add_shell(sh)?,
            None => eprintln!("bicycle_accelerating: no growth bound at level {GROWTH_LEVEL}: {}", r.reason),
        }
    }
    let growth = accelerating.certificate.shells.first().map_or(f64::NAN, |s| -s.rate);
    // The stopping generator synthesised to contain the manoeuvring funnel from clock 0.6 on
    // (`[synthesis].contains`, read from --out where `bicycle` was just saved).
    let stopping = generator(a, "bicycle_stopping_uturn", include_str!("../../examples/bicycle_stopping_uturn.toml"))?;
    for (stem, label, paper, scene, gens) in [
        (
            "uturn",
            "U-turn by waypoints with backward chaining (examples/scenes/uturn.json), accelerating → manoeuvring → stopping",
            "a robust plan through waypoints, each funnel fitting the next (Fig. 6a)",
            UTURN,
            vec![accelerating, bicycle.clone(), stopping],
        ),
        (
            "reach_avoid_waypoints",
            "reach-avoid by waypoints (examples/scenes/reach_avoid_waypoints.json), manoeuvring generator",
            "a provably robust plan with waypoints and collision-aware local steps (Fig. 7a)",
            REACH_AVOID_WAYPOINTS,
            vec![bicycle.clone()],
        ),
    ] {
        let ours = match plan_waypoints(&Scene::from_json(scene)?, &gens, &WaypointOptions::default()) {
            Err(e) => {
                all = false;
                format!("no plan: {e}")
            }
            Ok(o) => {
                let r = check_plan(&o.plan, &check_options(trials, 1, true))?;
                all &= o.certified && r.passed();
                let files = write_row(a, stem, &o.plan, Vec::new(), r.runs.clone())?;
                let legs: Vec<String> =
                    o.legs.iter().map(|l| format!("{} for {:.2} s (entry level {:.3})", l.generator, l.duration, l.entry_level)).collect();
                format!(
                    "legs (generator, duration, entry level): {}; {:.2} s, planned in {:.1} ms ({} legs evaluated){}; certified {}; check-plan {} ({} runs from {}: {} above the level bound, {} collisions, {} goal misses){files}",
                    legs.join(", "),
                    o.plan.duration,
                    o.plan.stats.planning_ms,
                    o.expansions,
                    if gens.len() > 1 { format!("; accelerating growth bound dV̂/dt ≤ {growth:.3}β") } else { String::new() },
                    if o.certified { "yes" } else { "NO" },
                    if r.passed() { "PASS" } else { "FAIL" },
                    r.trials,
                    r.start_level.map_or("the whole first funnel".to_string(), |l| format!("V̂ ≤ {l:.3}β")),
                    r.funnel_escapes,
                    r.collisions,
                    r.goal_misses
                )
            }
        };
        rows.push([label.into(), paper.into(), ours]);
    }

    if !a.no_library {
        use super::reproduce_library::Grid;
        let grid = if a.coarse_library { Grid::coarse() } else { Grid::paper() };
        eprintln!("== the funnel-library comparison ({} cases)", grid.xs.len() * grid.ys.len() * grid.speeds.len());
        let r = super::reproduce_library::run(&bicycle, &grid)?;
        let span = |v: &[f64]| format!("[{}, {}]", v[0], v[v.len() - 1]);
        let levels: Vec<String> = r.levels.iter().map(|(v, c)| format!("{v}: {c:.3}")).collect();
        rows.push([
            format!(
                "funnel-library comparison (Fig. 5): {} × {} target centres over {} × {}, {} initial speeds over {}",
                grid.xs.len(),
                grid.ys.len(),
                span(&grid.xs),
                span(&grid.ys),
                grid.speeds.len(),
                span(&grid.speeds)
            ),
            "one generator solves every case; a library needs at least 200 funnels".into(),
            format!(
                "{} cases, {} impossible for both (the start's funnel meets a wall); one generator + RRT: {}/{} solved, median {:.2} ms per case; library (the planner's references, each with the smallest certified shell level of its own box, v₀: c = {}): {} cases coverable, greedy cover of them with {} references (each covers v₀ ± {:.3} at most, so a continuous v₀ needs ≥ {} speed bins); {:.0} s in all",
                r.cases,
                r.impossible,
                r.generator_solved,
                r.cases - r.impossible,
                r.generator_median_ms,
                levels.join(", "),
                r.library_coverable,
                r.library_size,
                r.speed_half_width,
                (2.0 / (2.0 * r.speed_half_width)).ceil(),
                r.seconds
            ),
        ]);
    }
    outln!("| planning task | paper | ours |");
    outln!("| --- | --- | --- |");
    for row in &rows {
        outln!("| {} |", row.join(" | "));
    }
    Ok(all)
}
