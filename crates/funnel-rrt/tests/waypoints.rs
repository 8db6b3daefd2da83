//! The waypoint planner with backward chaining: the U-turn (examples/scenes/uturn.json) with the
//! accelerating, manoeuvring and stopping generators of tests/fixtures, and the reach-avoid scene
//! with waypoints (examples/scenes/reach_avoid_waypoints.json) with the manoeuvring one.
//!
//! The U-turn's one hard joint is accelerating → manoeuvring: the accelerating funnel at the
//! switch pokes out of the manoeuvring one (inclusion ratio ρ > 1), so only a sublevel set of it
//! fits. The accelerating generator's shell is a growth bound `dV̂/dt ≤ g·β` on
//! `c ≤ V̂/β ≤ 1`; from an entry level `r ≥ c` the level after the leg's `T_A` seconds is
//! `r + g·T_A`, and the switch needs `(r + g·T_A)·ρ² ≤ 1`. So the largest entry level is
//! `1/ρ² − g·T_A` — the test derives it from the shell and the ratio, and compares.

use funnel_core::FunnelGenerator;
use funnel_rrt::planner::waypoints::{plan_waypoints, WaypointOptions};
use funnel_rrt::switching::inclusion_ratio;
use funnel_rrt::{check_plan, CheckOptions, PlanningError, Scene};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().parent().unwrap()
}

fn fixture(f: &str) -> FunnelGenerator {
    FunnelGenerator::load(&root().join("tests/fixtures").join(f)).expect("the fixture")
}

fn scene(f: &str) -> Scene {
    Scene::from_json(&std::fs::read_to_string(root().join("examples/scenes").join(f)).unwrap()).unwrap()
}

fn uturn_generators() -> Vec<FunnelGenerator> {
    vec![fixture("bicycle_accelerating.json"), fixture("bicycle.json"), fixture("bicycle_stopping.json")]
}

#[test]
fn the_uturn_chains_accelerating_manoeuvring_and_stopping_funnels() {
    let gens = uturn_generators();
    let out = plan_waypoints(&scene("uturn.json"), &gens, &WaypointOptions::default()).unwrap();
    assert!(out.certified && out.problems.is_empty(), "{:?}", out.problems);
    let used: Vec<usize> = out.legs.iter().map(|l| l.generator).collect();
    assert_eq!(used, [0, 1, 2], "accelerate, manoeuvre, stop");
    // The stopping leg ends at its horizon (v_r = 0 only at t = T), the accelerating one
    // starts at clock 0 (v_r = 0 only at t = 0).
    let (acc, stop) = (&out.legs[0], &out.legs[2]);
    assert!(acc.clock0 == 0.0 && (stop.clock0 + stop.duration - 1.0).abs() < 1e-9, "{acc:?} {stop:?}");

    // The entry level, derived: 1/ρ² − g·T_A at the joint's reference.
    let plan = &out.plan;
    let joint = plan.segments.iter().position(|s| s.generator == 1).unwrap();
    let before = &plan.segments[joint - 1];
    let xr = &plan.segments[joint].states[0];
    let t_a = before.clock0 + before.dt * before.steps() as f64;
    let rho = inclusion_ratio(&gens[0].evaluator().unwrap(), t_a, &gens[1].evaluator().unwrap(), 0.0, xr).unwrap();
    assert!(rho > 1.0, "the whole accelerating funnel does not fit: ρ = {rho}");
    let shell = &gens[0].certificate.shells[0];
    assert!(!shell.is_decrease() && shell.is_certified());
    let want = 1.0 / (rho * rho) - (-shell.rate) * acc.duration;
    assert!(want > shell.level, "{want}");
    // Bisection to 2⁻³⁰ and the switching margin 1e-9 relative.
    assert!((out.entry_level - want).abs() < 1e-8, "entry level {} vs 1/ρ² − g·T = {want}", out.entry_level);
    // The manoeuvring funnel fits the stopping one whole; the last legs need nothing less.
    assert_eq!((out.legs[1].entry_level, out.legs[2].entry_level), (1.0, 1.0));

    // The reference passes the waypoints and ends at rest at the goal, turned by π.
    let sc = scene("uturn.json");
    let end = plan.segments.last().unwrap().states.last().unwrap();
    let goal = &sc.waypoints[2];
    assert!((end[0] - goal[0]).abs() < 1e-9 && (end[1] - goal[1]).abs() < 1e-9 && end[3].abs() < 1e-9, "{end:?}");
    assert!(funnel_core::system::wrap_angle(end[2] - goal[2]).abs() < 1e-9, "{end:?}");
    for w in &sc.waypoints[..2] {
        let hit = plan.segments.iter().any(|s| s.states.iter().any(|x| (x[0] - w[0]).hypot(x[1] - w[1]) < 1e-9));
        assert!(hit, "the reference passes {w:?}");
    }

    // The checker, from the file alone, with runs from the boundary of {V̂ ≤ r₀β} and inside.
    let report = check_plan(plan, &CheckOptions { trials: 400, ..Default::default() }).unwrap();
    assert!(report.passed(), "{report:?}");
    assert!((report.start_level.unwrap() - out.entry_level).abs() < 1e-6, "{:?}", report.start_level);
}

#[test]
fn a_funnel_not_affine_in_t_is_refused_by_the_planner_and_the_checker() {
    // V̂ + 10⁻³·t²·e_along²: still a funnel generator's shape, but of degree 2 in t, where the
    // funnel between samples is no longer inside the union of the samples' funnels.
    use funnel_core::Polynomial;
    let mut gens = uturn_generators();
    let plan = plan_waypoints(&scene("uturn.json"), &gens, &WaypointOptions::default()).unwrap().plan;
    let bump = &Polynomial::var("t").pow(2) * &Polynomial::var("e_along").pow(2);
    gens[0].v = &gens[0].v + &(1e-3 * &bump);
    gens[0].validate().unwrap();
    // Sealed again, as an attacker would: the checks of the form, not the seal, must catch it.
    gens[0].seal();
    let err = plan_waypoints(&scene("uturn.json"), &gens, &WaypointOptions::default()).unwrap_err().to_string();
    assert!(err.contains("not affine in t"), "{err}");
    let mut tampered = plan.clone();
    tampered.generators[0] = gens[0].clone();
    let report = check_plan(&tampered, &CheckOptions { trials: 0, ..Default::default() }).unwrap();
    assert!(report.problems.iter().any(|p| p.contains("not affine in t")), "{:?}", report.problems);
}

#[test]
fn without_the_growth_bound_the_uturn_has_no_chain() {
    let mut gens = uturn_generators();
    gens[0].certificate.shells.clear();
    let err = plan_waypoints(&scene("uturn.json"), &gens, &WaypointOptions::default()).unwrap_err();
    assert!(matches!(&err, PlanningError::NotFound(m) if m.contains("no chain")), "{err}");
}

#[test]
fn the_reach_avoid_scene_is_planned_through_its_waypoints() {
    let sc = scene("reach_avoid_waypoints.json");
    let out = plan_waypoints(&sc, &[fixture("bicycle.json")], &WaypointOptions::default()).unwrap();
    assert!(out.certified, "{:?}", out.problems);
    assert_eq!(out.legs.len(), sc.waypoints.len());
    for w in &sc.waypoints {
        let hit = out.plan.segments.iter().any(|s| s.states.iter().any(|x| (x[0] - w[0]).hypot(x[1] - w[1]) < 1e-9));
        assert!(hit, "the reference passes {w:?}");
    }
    // The shortest path of the first leg meets the wall at y = −3: the collision-aware local
    // step chose another (longer) word or turn, so more legs were evaluated than there are.
    assert!(out.expansions > out.legs.len());
    let report = check_plan(&out.plan, &CheckOptions { trials: 200, ..Default::default() }).unwrap();
    assert!(report.passed(), "{report:?}");
}

#[test]
fn bad_waypoint_requests_are_refused_with_the_reason() {
    let gens = uturn_generators();
    let mut sc = scene("uturn.json");
    sc.waypoints[0] = vec![-0.5, 0.09];
    let err = plan_waypoints(&sc, &gens, &WaypointOptions::default()).unwrap_err().to_string();
    assert!(err.contains("no speed") && err.contains("at rest"), "{err}");
    let mut sc = scene("reach_avoid_waypoints.json");
    sc.waypoints[0] = vec![0.0, 0.0];
    assert!(sc.validate().unwrap_err().to_string().contains("inside obstacle"));
    sc.waypoints[0] = vec![0.0, f64::NAN];
    assert!(sc.validate().unwrap_err().to_string().contains("finite"));
    let sc = scene("reach_avoid.json");
    let err = plan_waypoints(&sc, &gens, &WaypointOptions::default()).unwrap_err().to_string();
    assert!(err.contains("no waypoints"), "{err}");
    // The RRT does not follow waypoints: it refuses such a scene and names the planner that does.
    let err = funnel_rrt::Problem::new(scene("uturn.json"), gens.clone(), Default::default()).unwrap_err();
    assert!(err.to_string().contains("waypoint planner"), "{err}");
    let opts = WaypointOptions { turn_widths: vec![0.5], ..Default::default() };
    let err = plan_waypoints(&scene("uturn.json"), &gens, &opts).unwrap_err().to_string();
    assert!(err.contains("turn_widths"), "{err}");
}
