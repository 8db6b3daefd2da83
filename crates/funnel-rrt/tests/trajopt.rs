//! Trajectory optimisation for linear reference models: the pendulum's evasive manoeuvre
//! (examples/scenes/pendulum_evasive.json) with the two generators of tests/fixtures
//! (A: θ_r ≤ 0.5, u_r ≤ 0.738; B: θ_r ≤ 0.9, u_r ≤ 0.457), with their certified shells
//! (`*_dwell.json`) and without.
//!
//! The independent re-check reads only the returned plan file: it integrates the double
//! integrator in closed form, reads each segment's region from its embedded generator and the
//! funnel's half-width from the generator's own evaluator. Its tolerances: the QP keeps every
//! inequality `CONSTRAINT_MARGIN = 1e-6` inside (a hundred times Clarabel's `1e-8` stopping
//! tolerances) and the plan's states are re-propagated from `x_0`, so the inequalities are
//! checked with no tolerance at all; the dynamics (closed form against `Φ, Γ` of the matrix
//! exponential) to `1e-12` per step.

use funnel_core::FunnelGenerator;
use funnel_rrt::planner::trajopt::CONSTRAINT_MARGIN;
use funnel_rrt::{
    search_sequences, search_switch_times, Plan, PlanningError, Scene, Schedule, SwitchRule, TrajoptOptions,
    TrajoptProblem, TrajoptStatus,
};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().parent().unwrap()
}

fn fixture(f: &str) -> FunnelGenerator {
    FunnelGenerator::load(&root().join("tests/fixtures").join(f)).expect("the fixture")
}

/// The two generators with their shells (the dwell times of switching back).
fn generators() -> Vec<FunnelGenerator> {
    vec![fixture("pendulum_theta05_dwell.json"), fixture("pendulum_theta09_dwell.json")]
}

/// The same generators without shells: only the whole-funnel switching test.
fn generators_without_shells() -> Vec<FunnelGenerator> {
    vec![fixture("pendulum_theta05.json"), fixture("pendulum_theta09.json")]
}

fn scene_text() -> String {
    std::fs::read_to_string(root().join("examples/scenes/pendulum_evasive.json")).unwrap()
}

fn problem() -> TrajoptProblem {
    TrajoptProblem::new(Scene::from_json(&scene_text()).unwrap(), generators(), &TrajoptOptions::default())
        .expect("a valid problem")
}

/// Re-checks a plan of the evasive scene from its file alone (see the module doc).
fn recheck(plan: &Plan) {
    let plan = Plan::from_json(&plan.to_json()).expect("the plan file reads back");
    assert_eq!(plan.stats.planner, "trajopt");
    let [ws_t0, ws_lo, ws_t1, ws_hi] = plan.scene.workspace;
    assert!(ws_t0 <= 0.0 && plan.duration <= ws_t1);
    let obstacles: Vec<[f64; 4]> = plan
        .scene
        .obstacles
        .iter()
        .map(|o| match o.shape {
            funnel_rrt::Shape::Box(b) => b,
            _ => panic!("boxes only"),
        })
        .collect();
    let mut last_end: Option<Vec<f64>> = None;
    for (si, s) in plan.segments.iter().enumerate() {
        let g = &plan.generators[s.generator];
        let ev = g.evaluator().unwrap();
        let e = ev.project(0.0, &[0.0, 0.0], &[0]).unwrap();
        let (c, w) = (e.center[0], e.shape[(0, 0)].sqrt());
        let bound = |name: &str| {
            let k = g.region.bounds().iter().position(|b| b.name == name).unwrap();
            g.region.bounds_at(k, 0.0)
        };
        let (th, om, ur) = (bound("theta_r"), bound("omega_r"), bound("u_r"));
        if let Some(prev) = &last_end {
            assert_eq!(prev, &s.states[0], "segments join");
        }
        for (k, u) in s.inputs.iter().enumerate() {
            let (x, h, u) = (&s.states[k], s.dt, u[0]);
            assert!(ur.0 <= u && u <= ur.1, "segment {si} step {k}: u = {u} outside {ur:?}");
            // Dynamics: the double integrator in closed form.
            let next = [x[0] + h * x[1] + 0.5 * h * h * u, x[1] + h * u];
            for (a, b) in next.iter().zip(&s.states[k + 1]) {
                assert!((a - b).abs() <= 1e-12, "segment {si} step {k}: dynamics");
            }
            // The continuous reference at 64 sub-steps: in the region, and its funnel (grown by
            // nothing: we test the continuous funnel itself) clear of every obstacle present.
            for j in 0..=64 {
                let tau = h * j as f64 / 64.0;
                let (theta, omega) = (x[0] + tau * x[1] + 0.5 * tau * tau * u, x[1] + tau * u);
                assert!(th.0 <= theta && theta <= th.1, "segment {si} step {k}: θ_r = {theta} outside {th:?}");
                assert!(om.0 <= omega && omega <= om.1, "segment {si} step {k}: ω_r = {omega} outside {om:?}");
                let t = s.t0 + h * k as f64 + tau;
                let (lo, hi) = (theta + c - w, theta + c + w);
                assert!(ws_lo <= lo && hi <= ws_hi, "t = {t}: funnel leaves the workspace");
                for b in &obstacles {
                    let present = b[0] <= t && t <= b[2];
                    assert!(!present || lo > b[3] || hi < b[1], "t = {t}: funnel [{lo}, {hi}] meets obstacle {b:?}");
                }
            }
        }
        last_end = s.states.last().cloned();
    }
    // The goal: the final funnel interval inside the goal box, at a time in its range.
    let funnel_rrt::Shape::Box(goal) = plan.scene.goal else { panic!("box goal") };
    let last = plan.segments.last().unwrap();
    let g = &plan.generators[last.generator];
    let e = g.evaluator().unwrap().project(0.0, &[0.0, 0.0], &[0]).unwrap();
    let theta = last.states.last().unwrap()[0];
    let (lo, hi) = (theta + e.center[0] - e.shape[(0, 0)].sqrt(), theta + e.center[0] + e.shape[(0, 0)].sqrt());
    assert!(goal[0] <= plan.duration && plan.duration <= goal[2]);
    assert!(goal[1] <= lo && hi <= goal[3], "final funnel [{lo}, {hi}] not in the goal {goal:?}");
    assert_eq!(plan.start, vec![0.0, 0.0]);
    assert_eq!(plan.segments[0].states[0], plan.start, "the reference starts at the true start");
}

#[test]
fn each_generator_alone_is_infeasible_and_the_sequence_is_solved() {
    let p = problem();
    let opts = TrajoptOptions::default();
    assert_eq!(p.n_steps, 160, "the first step count in the goal's time range: 8 s / 0.05 s");
    // Both funnels are ±0.1996 wide in θ (the tracking bound e_θ ≤ 0.2 decides it).
    assert!((p.half_width(0) - 0.1996).abs() < 1e-3 && (p.half_width(1) - 0.1996).abs() < 1e-3);
    for g in [0, 1] {
        let r = p.solve(&Schedule { sequence: vec![g], switch_steps: vec![] }, &opts);
        assert_eq!(r.status, TrajoptStatus::Infeasible, "generator {g} alone");
        assert!(r.plan.is_none() && !r.certified);
    }
    let s = search_switch_times(&p, &[0, 1, 0], &opts);
    let best = s.best.expect("the sequence 0.5 → 0.9 → 0.5 is feasible");
    assert_eq!(best.status, TrajoptStatus::Solved);
    let plan = best.plan.as_ref().unwrap();
    assert_eq!(plan.segments.len(), 3);
    assert_eq!(plan.generators.len(), 2);
    recheck(plan);
    // Neither whole funnel lies inside the other (ratios ≈ 1.80 and 2.17), yet both joints pass
    // the level rule: A's level stays at its shell's 0.28 in |θ_r| ≤ 0.05 (0.28·1.80² < 1), and
    // B dwells in |θ_r| ≤ 0.1 until its level is below 1/2.17² ≈ 0.212.
    assert_eq!(best.joints.len(), 2);
    for j in &best.joints {
        assert!(j.inclusion_ratio > 1.7, "{j:?}");
        assert!(j.can_switch && j.level_after < 1.0, "{j:?}");
        assert!((j.level_after - j.level_before * j.inclusion_ratio.powi(2)).abs() < 1e-9, "{j:?}");
    }
    assert!(best.certified);
    // check-plan, from the file alone, re-derives the same: consistent, and no run exceeds the
    // level bound the rule relies on.
    let r = funnel_rrt::check_plan(plan, &funnel_rrt::CheckOptions { trials: 200, ..Default::default() }).unwrap();
    assert!(r.passed(), "{:?}", r.problems);
    assert!(r.start_level.is_some_and(|l| l > 0.0 && l < 1.0), "{:?}", r.start_level);
    // The same plan with its generators' shells removed: the joints are not sound, and the
    // checker says so.
    let mut stripped = plan.clone();
    stripped.generators.iter_mut().for_each(|g| {
        g.certificate.shells.clear();
        // Sealed again, as an attacker would: the joints, not the seal, must catch it.
        g.seal();
    });
    let r = funnel_rrt::check_plan(&stripped, &funnel_rrt::CheckOptions { trials: 0, ..Default::default() }).unwrap();
    assert!(!r.passed() && r.problems.iter().any(|m| m.contains("not sound")), "{:?}", r.problems);
    // The same schedule solved directly gives the same plan, and one QP (one admissible side).
    let again = p.solve(&best.schedule, &opts);
    assert_eq!(again.qps, 1);
    assert_eq!(again.cost, best.cost);
}

#[test]
fn the_sequence_search_finds_the_evasive_manoeuvre() {
    let p = problem();
    let s = search_sequences(&p, 3, &TrajoptOptions::default()).unwrap();
    let feasible: Vec<&Vec<usize>> = s.sequences.iter().filter(|(_, ok)| *ok).map(|(q, _)| q).collect();
    // A must start (B alone cannot climb above the obstacle in time, from rest); the cheapest
    // plan stays in B to the goal.
    assert_eq!(feasible, vec![&vec![0, 1], &vec![0, 1, 0]], "{:?}", s.sequences);
    let best = s.best.unwrap();
    assert_eq!(best.schedule.sequence, vec![0, 1]);
    assert!(best.certified);
    recheck(best.plan.as_ref().unwrap());
    // Four generators are refused (the enumeration is for a handful).
    let mut four = generators();
    four.extend(generators());
    let p4 = TrajoptProblem::new(Scene::from_json(&scene_text()).unwrap(), four, &TrajoptOptions::default()).unwrap();
    assert!(matches!(search_sequences(&p4, 3, &TrajoptOptions::default()), Err(PlanningError::Option { .. })));
}

#[test]
fn without_shells_switching_back_is_refused_with_the_reason() {
    let p = TrajoptProblem::new(
        Scene::from_json(&scene_text()).unwrap(),
        generators_without_shells(),
        &TrajoptOptions::default(),
    )
    .unwrap();
    let r = p.solve(&Schedule { sequence: vec![0, 1, 0], switch_steps: vec![7, 150] }, &TrajoptOptions::default());
    assert!(
        matches!(&r.status, TrajoptStatus::Refused(m) if m.contains("funnel dwell") && m.contains("inclusion ratio")),
        "{:?}",
        r.status
    );
    let s = search_switch_times(&p, &[0, 1, 0], &TrajoptOptions::default());
    assert_eq!(s.status(), TrajoptStatus::Infeasible);
}

#[test]
fn the_dwell_rule_constrains_switch_steps() {
    let p = problem();
    let rule = |d| TrajoptOptions { switch_rule: SwitchRule { min_dwell_steps: d }, ..TrajoptOptions::default() };
    let best = search_switch_times(&p, &[0, 1, 0], &rule(0)).best.unwrap();
    let [s1, s2] = best.schedule.switch_steps[..] else { panic!() };
    // A dwell longer than the stretch in B found: the schedule is refused, not solved.
    let r = p.solve(&best.schedule, &rule(s2 - s1 + 1));
    assert!(matches!(&r.status, TrajoptStatus::Refused(m) if m.contains("at least")), "{:?}", r.status);
    // A dwell no schedule can meet makes the search infeasible.
    let s = search_switch_times(&p, &[0, 1, 0], &rule(p.n_steps));
    assert_eq!(s.status(), TrajoptStatus::Infeasible);
    assert_eq!(s.schedules, 0);
    // Bad schedules are refused with the reason.
    for (seq, steps, why) in [
        (vec![0, 1], vec![], "needs 1 switch steps"),
        (vec![0, 0], vec![10], "repeats"),
        (vec![0, 1, 0], vec![30, 20], "increasing"),
        (vec![0, 2], vec![10], "does not exist"),
    ] {
        let r = p.solve(&Schedule { sequence: seq, switch_steps: steps }, &rule(0));
        assert!(matches!(&r.status, TrajoptStatus::Refused(m) if m.contains(why)), "{why}: {:?}", r.status);
    }
}

#[test]
fn the_qp_keeps_its_margin() {
    // The margin is far above Clarabel's tolerances and far below the scene's scales.
    const { assert!(CONSTRAINT_MARGIN >= 100.0 * 1e-8 && CONSTRAINT_MARGIN <= 1e-4) };
    let p = problem();
    let best = search_switch_times(&p, &[0, 1, 0], &TrajoptOptions::default()).best.unwrap();
    let plan = best.plan.unwrap();
    // The reference passes above the obstacle (θ ≥ 0.4) by the funnel and the swept margin.
    let w = p.half_width(1);
    let delta = 0.5 * 0.05 * 1.0;
    for (t, k, j) in plan.samples() {
        if (1.7 - 0.025..=2.7 + 0.025).contains(&t) {
            let theta = plan.segments[k].states[j][0];
            assert!(theta - w - delta >= 0.4 + 0.9 * CONSTRAINT_MARGIN, "t = {t}: θ_r = {theta}");
        }
    }
}

#[test]
fn scenes_and_models_it_cannot_plan_are_refused_with_the_reason() {
    let opts = TrajoptOptions::default();
    // No coords: the position plane; trajopt plans in state coordinates.
    let no_coords = Scene::from_json(&scene_text().replace(r#" "coords": ["t", "theta"],"#, "")).unwrap();
    assert_eq!(no_coords.coords, None);
    let e = TrajoptProblem::new(no_coords, generators(), &opts).unwrap_err().to_string();
    assert!(e.contains("state coordinates") && e.contains("coords"), "{e}");
    // An unknown coordinate names itself and the system's states.
    let bad = Scene::from_json(&scene_text().replace(r#""theta"]"#, r#""phi"]"#)).unwrap();
    let e = TrajoptProblem::new(bad, generators(), &opts).unwrap_err().to_string();
    assert!(e.contains("`phi`") && e.contains("theta") && e.contains("omega"), "{e}");
    // A nonlinear reference model (the kinematic car of the bicycle) is refused.
    let car = Scene::from_json(
        r#"{"workspace": [0, -5, 6, 5], "coords": ["t", "x"], "obstacles": [],
            "start": [0, 0, 0, 1], "goal": {"box": [3.8, -1, 4.8, 1]}}"#,
    )
    .unwrap();
    let e = TrajoptProblem::new(car, vec![fixture("bicycle.json")], &opts).unwrap_err().to_string();
    assert!(e.contains("linear reference model") && e.contains("not linear"), "{e}");
    // A goal time no step count reaches.
    let e = TrajoptProblem::new(
        Scene::from_json(&scene_text()).unwrap(),
        generators(),
        &TrajoptOptions { steps: Some(10), ..opts.clone() },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("goal's time range"), "{e}");
}

#[test]
fn the_rrt_and_the_checker_refuse_a_scene_in_state_coordinates() {
    // Both read the position plane: reading (t, θ) as positions would check the wrong thing.
    let scene = funnel_rrt::Scene::from_json(
        &std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/pendulum_evasive.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let g = funnel_core::FunnelGenerator::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/pendulum_theta05.json"),
    )
    .unwrap();
    let e = funnel_rrt::Problem::new(scene, vec![g], funnel_rrt::ProblemOptions::default()).unwrap_err();
    assert!(e.to_string().contains("trajectory optimisation"), "{e}");
}
