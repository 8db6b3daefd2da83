//! Waypoints from the shell: `funnel dwell --growth` certifies a growth bound where nothing
//! decreases, `funnel plan` on a scene with waypoints runs the waypoint planner (the U-turn with
//! the accelerating, manoeuvring and stopping generators), and `funnel check-plan` passes the
//! plan with its runs started inside the entry level; a generator set with no chain is exit 5.

mod common;
use common::funnel;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("waypoints", name)
}

const UTURN: &str = "examples/scenes/uturn.json";
const GENERATORS: [&str; 6] = [
    "-g",
    "tests/fixtures/bicycle_accelerating.json",
    "-g",
    "tests/fixtures/bicycle.json",
    "-g",
    "tests/fixtures/bicycle_stopping.json",
];

#[test]
fn dwell_certifies_a_growth_bound_where_nothing_decreases() {
    // Over the whole region the θ_r ≤ 0.5 pendulum's level 0.2 has no decrease (exit 3 without
    // --growth, in tests/cli_evasive.rs); with --growth it gets a certified growth bound.
    let out = tmp("growth.json");
    let (code, text, err) = funnel(&[
        "dwell",
        "tests/fixtures/pendulum_theta05.json",
        "--level",
        "0.2",
        "--growth",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("(a growth bound)") && text.contains("no dwell"), "{text}");
    let g = funnel_core::FunnelGenerator::load(&out).unwrap();
    let s = &g.certificate.shells[0];
    assert!(s.is_certified() && !s.is_decrease(), "{s:?}");
    let (code, text, _) = funnel(&["show", out.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(text.contains("a growth bound") && text.contains("certified"), "{text}");
}

#[test]
fn the_uturn_is_planned_checked_and_drawn() {
    let (plan, svg, mcap) = (tmp("uturn.json"), tmp("uturn.svg"), tmp("uturn.mcap"));
    let mut args = vec!["plan", UTURN];
    args.extend(GENERATORS);
    args.extend(["-o", plan.to_str().unwrap(), "--svg", svg.to_str().unwrap(), "--mcap", mcap.to_str().unwrap()]);
    let (code, text, err) = funnel(&args);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("3 legs") && text.contains("certified         yes"), "{text}");
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.contains(r#"id="waypoints""#) && svg_text.contains("planner waypoints"));
    assert!(std::fs::metadata(&mcap).unwrap().len() > 0);

    let mut args = vec!["plan", UTURN, "--json"];
    args.extend(GENERATORS);
    let (code, text, _) = funnel(&args);
    assert_eq!(code, 0);
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    let gens: Vec<u64> = j["legs"].as_array().unwrap().iter().map(|l| l["generator"].as_u64().unwrap()).collect();
    assert_eq!(gens, [0, 1, 2]);
    let entry = j["entry_level"].as_f64().unwrap();
    assert!(entry > 0.05 && entry < 1.0, "{j}");

    let (code, text, err) = funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "300"]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("result            PASS") && text.contains(&format!("V/beta = {entry:.6}")), "{text}");
}

#[test]
fn no_chain_is_exit_5_and_rrt_options_are_refused() {
    // The manoeuvring generator alone cannot start from rest.
    let (code, text, err) = funnel(&["plan", UTURN, "-g", "tests/fixtures/bicycle.json"]);
    assert_eq!(code, 5, "{text}{err}");
    assert!(text.contains("NO PLAN") && text.contains("no chain"), "{text}");
    let mut args = vec!["plan", UTURN, "--runs", "3"];
    args.extend(GENERATORS);
    let (code, _, err) = funnel(&args);
    assert_eq!(code, 1);
    assert!(err.contains("waypoints"), "{err}");
}
