//! The funnel-tree RRT end to end on the vehicle generator (tests/fixtures/bicycle.json): the
//! reach-avoid scene, scenes it has never seen, determinism, refusals, and the independent
//! re-check catching tampered plans.

use funnel_core::FunnelGenerator;
use funnel_rrt::{
    check_plan, plan, CheckOptions, Obstacle, Plan, PlannerOptions, PlanningError, Problem, ProblemOptions, Scene,
    Shape,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn vehicle() -> FunnelGenerator {
    FunnelGenerator::load(&root("tests/fixtures/bicycle.json")).unwrap()
}

fn reach_avoid() -> Scene {
    Scene::from_json(&std::fs::read_to_string(root("examples/scenes/reach_avoid.json")).unwrap()).unwrap()
}

fn solve(scene: Scene, gens: Vec<FunnelGenerator>, seed: u64) -> (Plan, funnel_rrt::PlanStats) {
    let problem = Problem::new(scene, gens, ProblemOptions::default()).unwrap();
    let o = plan(&problem, &PlannerOptions { seed, ..PlannerOptions::default() }).unwrap();
    let p = o.plan.unwrap_or_else(|| panic!("seed {seed}: no plan: {:?}", o.failure));
    (p, o.stats)
}

#[test]
fn reach_avoid_plans_pass_the_independent_check() {
    let mut durations = Vec::new();
    for seed in 1..=5 {
        let (p, stats) = solve(reach_avoid(), vec![vehicle()], seed);
        // At the top speed 2.5 m/s the straight line alone takes 4.8 s.
        assert!(p.duration > 4.8 && p.duration < 25.0, "seed {seed}: duration {}", p.duration);
        durations.push(p.duration);
        assert!(stats.duration_before_shortcut >= p.duration - 1e-9);
        let r = check_plan(&p, &CheckOptions { trials: 20, seed, ..CheckOptions::default() }).unwrap();
        assert!(r.passed(), "seed {seed}: {r:?}");
        assert!(r.reference_error < 1e-8, "{}", r.reference_error);
        // The reference never stops: the region keeps v_r ≥ 0.5.
        assert!(p.segments.iter().flat_map(|s| &s.states).all(|x| x[3] >= 0.5 - 1e-9));
    }
    durations.sort_by(f64::total_cmp);
    assert!(durations[2] <= 15.0, "median duration {durations:?}");
}

#[test]
fn the_same_seed_gives_the_same_plan_file() {
    let (mut a, _) = solve(reach_avoid(), vec![vehicle()], 7);
    let (mut b, _) = solve(reach_avoid(), vec![vehicle()], 7);
    a.stats.planning_ms = 0.0;
    b.stats.planning_ms = 0.0;
    assert_eq!(a.to_json(), b.to_json());
    let back = Plan::from_json(&a.to_json()).unwrap();
    assert_eq!(back, a);
}

/// A slalom the planner has never seen: walls across the workspace with a gap at a random
/// side and position, and random discs, boxes and triangles between them.
fn random_scene(rng: &mut ChaCha8Rng) -> Scene {
    let mut obstacles = Vec::new();
    let walls = rng.gen_range(2..=4);
    for k in 0..walls {
        let y = -4.5 + 9.0 * (k as f64 + 0.5) / walls as f64;
        let gap = rng.gen_range(-3.0..3.0);
        let half = rng.gen_range(1.1..1.8);
        obstacles.push(Obstacle { shape: Shape::Box([-6.0, y - 0.25, gap - half, y + 0.25]), time_window: None });
        obstacles.push(Obstacle { shape: Shape::Box([gap + half, y - 0.25, 6.0, y + 0.25]), time_window: None });
    }
    for _ in 0..rng.gen_range(0..6) {
        let c = [rng.gen_range(-5.0..5.0), rng.gen_range(-4.0..4.0)];
        let r = rng.gen_range(0.15..0.4);
        let shape = match rng.gen_range(0..3) {
            0 => Shape::Disc { center: c, radius: r },
            1 => Shape::Box([c[0] - r, c[1] - r, c[0] + r, c[1] + r]),
            _ => Shape::Polygon(vec![[c[0] - r, c[1] - r], [c[0] + r, c[1] - r], [c[0], c[1] + r]]),
        };
        obstacles.push(Obstacle { shape, time_window: None });
    }
    let scene = Scene {
        workspace: [-6.0, -8.0, 6.0, 8.0],
        obstacles,
        start: vec![rng.gen_range(-3.0..3.0), -6.5, rng.gen_range(-0.5..0.5), 1.0],
        goal: Shape::Box([-1.5, 5.5, 1.5, 7.5]),
        coords: None,
        waypoints: vec![],
    };
    scene.validate().unwrap();
    scene
}

#[test]
fn scenes_it_has_never_seen_are_solved_and_checked() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    for k in 0..12 {
        let scene = random_scene(&mut rng);
        let (p, _) = solve(scene.clone(), vec![vehicle()], k + 1);
        let r = check_plan(&p, &CheckOptions { trials: 4, seed: k, ..CheckOptions::default() }).unwrap();
        assert!(r.passed(), "scene {k}: {scene:?}\n{r:?}");
    }
}

#[test]
fn moving_obstacles_are_avoided_in_time() {
    // A wall across the corridor that exists only for the first 1.5 s: the plan must not be
    // inside it while it is there; it is either waited out (impossible: v ≥ 0.5) or avoided.
    let mut scene = reach_avoid();
    scene.obstacles.push(Obstacle { shape: Shape::Box([-5.0, -5.2, 5.0, -4.9]), time_window: Some([0.0, 1.2]) });
    let (p, _) = solve(scene, vec![vehicle()], 3);
    let r = check_plan(&p, &CheckOptions { trials: 10, ..CheckOptions::default() }).unwrap();
    assert!(r.passed(), "{r:?}");
    // The same plan, with the wall made permanent, fails the check: the window mattered.
    let mut p2 = p.clone();
    p2.scene.obstacles.last_mut().unwrap().time_window = None;
    let r2 = check_plan(&p2, &CheckOptions { trials: 0, ..CheckOptions::default() }).unwrap();
    assert!(!r2.passed() && r2.problems[0].contains("obstacle 6"), "{:?}", r2.problems);
}

#[test]
fn tampered_plans_fail_the_check() {
    let (p, _) = solve(reach_avoid(), vec![vehicle()], 1);
    // A state moved by 1 mm: the reference model does not produce it.
    let mut moved = p.clone();
    moved.segments[2].states[1][0] += 1e-3;
    let r = check_plan(&moved, &CheckOptions { trials: 0, ..CheckOptions::default() }).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("is not the reference model's solution")), "{:?}", r.problems);
    // An input outside the region (u_r2 beyond the certified steering range).
    let mut fast = p.clone();
    fast.segments[1].inputs[0][1] = 0.9;
    let r = check_plan(&fast, &CheckOptions { trials: 0, ..CheckOptions::default() }).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("region")), "{:?}", r.problems);
    // A small obstacle on the reference itself: the funnel meets it.
    let mut blocked = p.clone();
    let mid = &blocked.segments[blocked.segments.len() / 2].states[0];
    let c = [mid[0], mid[1]];
    blocked.scene.obstacles.push(Obstacle { shape: Shape::Disc { center: c, radius: 0.05 }, time_window: None });
    let r = check_plan(&blocked, &CheckOptions { trials: 0, ..CheckOptions::default() }).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("meets obstacle")), "{:?}", r.problems);
    // A goal moved away.
    let mut lost = p;
    lost.scene.goal = Shape::Box([3.0, 5.0, 4.5, 7.0]);
    let r = check_plan(&lost, &CheckOptions { trials: 3, ..CheckOptions::default() }).unwrap();
    assert!(r.problems.iter().any(|m| m.contains("goal")) && r.goal_misses == 3, "{r:?}");
}

fn refused(scene: Scene, gens: Vec<FunnelGenerator>, opts: ProblemOptions) -> String {
    Problem::new(scene, gens, opts).map(|_| ()).unwrap_err().to_string()
}

#[test]
fn bad_problems_are_refused_with_the_reason() {
    let mut uncertified = vehicle();
    uncertified.certificate.sos_check_passed = false;
    let e = refused(reach_avoid(), vec![uncertified.clone()], ProblemOptions::default());
    assert!(e.contains("not certified") && e.contains("--allow-uncertified"), "{e}");
    assert!(Problem::new(reach_avoid(), vec![uncertified], ProblemOptions { allow_uncertified: true }).is_ok());

    let mut stopped = reach_avoid();
    stopped.start = vec![0.0, -6.0, 0.0, 0.0];
    let e = refused(stopped, vec![vehicle()], ProblemOptions::default());
    assert!(e.contains("outside its funnel"), "{e}");

    let mut close = reach_avoid();
    close.obstacles.push(Obstacle { shape: Shape::Disc { center: [0.12, -6.0], radius: 0.1 }, time_window: None });
    let e = refused(close, vec![vehicle()], ProblemOptions::default());
    assert!(e.contains("meets obstacle 6"), "{e}");

    let mut tiny = reach_avoid();
    tiny.goal = Shape::Box([-0.1, 5.9, 0.1, 6.1]);
    let e = refused(tiny, vec![vehicle()], ProblemOptions::default());
    assert!(e.contains("smaller than every funnel"), "{e}");

    let mut short = reach_avoid();
    short.start = vec![0.0, -6.0];
    let e = refused(short, vec![vehicle()], ProblemOptions::default());
    assert!(e.contains("4 states"), "{e}");

    let di = FunnelGenerator::load(&root("tests/fixtures/double_integrator_lqr.json")).unwrap();
    let e = refused(reach_avoid(), vec![vehicle(), di], ProblemOptions { allow_uncertified: true });
    assert!(e.contains("generator 1") && e.contains("double_integrator"), "{e}");

    let e = refused(reach_avoid(), vec![], ProblemOptions::default());
    assert!(e.contains("at least one generator"), "{e}");

    // Out-of-range planner options are refused, not clamped.
    let problem = Problem::new(reach_avoid(), vec![vehicle()], ProblemOptions::default()).unwrap();
    let bad = plan(&problem, &PlannerOptions { goal_bias: 1.5, ..PlannerOptions::default() }).unwrap_err();
    assert!(matches!(bad, PlanningError::Option { name: "goal_bias", .. }), "{bad}");
}

#[test]
fn an_unreachable_goal_ends_within_the_limit_with_the_reason() {
    let mut walled = reach_avoid();
    walled.obstacles.push(Obstacle { shape: Shape::Box([-5.0, 4.0, 5.0, 4.4]), time_window: None });
    let problem = Problem::new(walled, vec![vehicle()], ProblemOptions::default()).unwrap();
    let o = plan(&problem, &PlannerOptions { max_iterations: 3000, ..PlannerOptions::default() }).unwrap();
    assert!(o.plan.is_none());
    assert!(o.failure.as_deref().unwrap().contains("3000 samples"), "{:?}", o.failure);
    assert!(o.stats.nodes > 10);
}

#[test]
fn a_raised_cancel_flag_stops_the_search_with_the_reason() {
    // The walled scene has no plan: without the flag the search would run to its limit.
    let mut walled = reach_avoid();
    walled.obstacles.push(Obstacle { shape: Shape::Box([-5.0, 4.0, 5.0, 4.4]), time_window: None });
    let problem = Problem::new(walled, vec![vehicle()], ProblemOptions::default()).unwrap();
    let cancel = funnel_core::CancelFlag::new();
    cancel.cancel();
    let o = plan(&problem, &PlannerOptions { cancel: Some(cancel), ..PlannerOptions::default() }).unwrap();
    assert!(o.plan.is_none());
    assert_eq!(o.failure.as_deref(), Some("interrupted"));
    assert!(o.stats.iterations <= 32, "stopped at the first check: {}", o.stats.iterations);
}

#[test]
fn a_change_of_generator_happens_only_where_the_switching_test_holds() {
    // A smaller funnel `V̂' = 1.25 V̂` (inside the vehicle's): switching small → large is safe,
    // large → small is not. Not certified on its own, so allowed explicitly.
    let large = vehicle();
    let mut small = vehicle();
    small.name = "small".into();
    small.v = 1.25 * &small.v;
    // An edited generator is no longer the certified one: unsealed, it plans only uncertified.
    small.certificate.digests.clear();
    let problem = Problem::new(reach_avoid(), vec![small, large], ProblemOptions { allow_uncertified: true }).unwrap();
    assert_eq!(problem.start_generator, 0);
    let mut switched = 0;
    for seed in 1..=6 {
        let o = plan(&problem, &PlannerOptions { seed, switch_bias: 0.5, ..PlannerOptions::default() }).unwrap();
        let p = o.plan.unwrap();
        for w in p.segments.windows(2) {
            assert!(
                !(w[0].generator == 1 && w[1].generator == 0),
                "seed {seed}: a switch from the large funnel into the small one"
            );
            switched += (w[0].generator != w[1].generator) as u32;
        }
        let r = check_plan(&p, &CheckOptions { trials: 0, ..CheckOptions::default() }).unwrap();
        // The edited generator is reported as uncertified, first; nothing else may be wrong.
        assert!(r.problems[0].contains("generator 0 (`small`) is not certified"), "seed {seed}: {:?}", r.problems);
        assert!(r.problems[1..].is_empty(), "seed {seed}: {:?}", r.problems);
    }
    assert!(switched > 0, "no plan used the switch");
}

#[test]
fn a_plan_too_long_to_simulate_is_refused_not_run() {
    // A plan whose steps are stretched to a million seconds: simulating it would need 5·10^11
    // steps (the fuzzer found this: it ran out of memory before the limit existed).
    let (mut p, _) = solve(reach_avoid(), vec![vehicle()], 1);
    let stretch = 1e6 / p.duration;
    let mut t = 0.0;
    for s in &mut p.segments {
        s.t0 = t;
        s.dt *= stretch;
        t = s.t_end();
    }
    p.duration = t;
    let e = check_plan(&p, &CheckOptions { trials: 1, ..CheckOptions::default() }).unwrap_err().to_string();
    assert!(e.contains("MAX_RUN_STEPS"), "{e}");
    let e = check_plan(&p, &CheckOptions { trials: 0, ..CheckOptions::default() }).map(|r| r.passed());
    assert_eq!(e, Ok(false), "without runs it is checked, and fails: the stretched reference is not the model's");
    // One step of 1e308 s: the plan's end time is infinite, which the joint tests alone miss
    // (the fuzzer found it: the simulation then ran out of memory).
    let (mut q, _) = solve(reach_avoid(), vec![vehicle()], 1);
    q.segments[2].dt = 1e308;
    let e = Plan::from_json(&q.to_json()).unwrap_err().to_string();
    assert!(e.contains("segment 2 ends at t = inf"), "{e}");
}

#[test]
fn a_start_already_in_the_goal_still_gets_a_plan_of_at_least_one_step() {
    // The goal box holds the start's funnel. The plan used to have no segment, which its own
    // validation refused (found from Python, where it could be made but not saved and loaded).
    let mut scene = reach_avoid();
    scene.goal = Shape::Box([-2.0, -8.0, 2.0, -4.0]);
    let (p, _) = solve(scene, vec![vehicle()], 1);
    assert!(!p.segments.is_empty() && p.duration > 0.0);
    p.validate().unwrap();
    let back = Plan::from_json(&p.to_json()).unwrap();
    let r = check_plan(&back, &CheckOptions { trials: 10, ..CheckOptions::default() }).unwrap();
    assert!(r.passed(), "{r:?}");
}

#[test]
fn plan_file_errors_are_typed_with_the_parts_they_name() {
    use funnel_rrt::{PlanError, SceneError};
    let (p, _) = solve(reach_avoid(), vec![vehicle()], 1);
    let mut v: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
    v["format"] = "funnelgen.plan/0".into();
    assert_eq!(Plan::from_json(&v.to_string()), Err(PlanError::Format { found: Some("funnelgen.plan/0".into()) }));
    let mut v: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
    let last = v["segments"].as_array().unwrap().len() - 1;
    v["segments"][last]["dt"] = (-1.0).into();
    let e = Plan::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(e, PlanError::Inconsistent { segment: Some(k), .. } if k == last), "{e:?}");
    let mut v: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
    v["system"] = "pendulum".into();
    let e = Plan::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(e, PlanError::Metadata { field: "system", .. }), "{e:?}");
    assert!(e.to_string().contains("`system` is `pendulum`, but generator 0 is for the system `bicycle`"), "{e}");
    let mut v: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
    v["generators"] = serde_json::json!([]);
    assert_eq!(Plan::from_json(&v.to_string()), Err(PlanError::NoGenerator));
    let mut v: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
    v["scene"]["obstacles"][0]["time_window"] = serde_json::json!([2.0, 1.0]);
    assert_eq!(
        Plan::from_json(&v.to_string()),
        Err(PlanError::Scene(SceneError::TimeWindow { obstacle: 0, window: [2.0, 1.0] }))
    );
    // From a file: the path, and inside it the cause; the message names both once.
    let dir = std::env::temp_dir().join(format!("funnel-plan-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("plan.json");
    std::fs::write(&f, "not json").unwrap();
    let e = Plan::load(&f).unwrap_err();
    match &e {
        PlanError::InFile { path, error } => {
            assert_eq!(path, &f);
            assert!(matches!(**error, PlanError::Parse(_)), "{error:?}");
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(text.starts_with("invalid plan: ") && text.contains("plan.json: not valid JSON"), "{text}");
    assert_eq!(text.matches("invalid plan").count(), 1, "{text}");
    assert!(matches!(Plan::load(&dir.join("missing.json")), Err(PlanError::Io { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
    // Check options and work limits.
    let e = check_plan(&p, &CheckOptions { dt: 0.0, ..CheckOptions::default() }).unwrap_err();
    assert!(matches!(e, PlanError::Options(_)), "{e:?}");
}
