//! `funnel plan` and `funnel check-plan` end to end: a plan is written and passes the check,
//! `--runs --json` reports every seed, no plan exits 5 with the summary, a tampered plan exits
//! 4, bad input exits 1 with the reason and writes nothing; a plan in space is checked the same.

mod common;
use common::funnel;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("plan", name)
}

const SCENE: &str = "examples/scenes/reach_avoid.json";
const GEN: &str = "tests/fixtures/bicycle.json";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_plan_is_written_and_passes_its_check() {
    let (plan, svg, mcap) = (tmp("ra.json"), tmp("ra.svg"), tmp("ra.mcap"));
    let (code, out, err) =
        funnel(&["plan", SCENE, "-g", GEN, "-o", s(&plan), "--svg", s(&svg), "--mcap", s(&mcap), "--seed", "2"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("found") && out.contains("collision checks"), "{out}");
    let text = std::fs::read_to_string(&plan).unwrap();
    assert!(text.contains("\"format\": \"funnelgen.plan/1\""));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") || svg_text.starts_with("<?xml"), "{}", &svg_text[..80]);
    assert!(std::fs::metadata(&mcap).unwrap().len() > 1000);
    let (code, out, err) = funnel(&["check-plan", s(&plan), "--trials", "30"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("funnel escapes    0") && out.contains("PASS"), "{out}");
}

#[test]
fn runs_report_every_seed_as_json() {
    let (code, out, err) = funnel(&["plan", SCENE, "-g", GEN, "--runs", "4", "--json", "--check-trials", "5"]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for (k, r) in runs.iter().enumerate() {
        assert_eq!(r["seed"], (k + 1) as u64);
        assert_eq!(r["success"], true);
        assert_eq!(r["check_passed"], true);
        assert!(r["planning_ms"].as_f64().unwrap() > 0.0 && r["duration_s"].as_f64().unwrap() > 4.8);
        assert!(r["nodes"].as_u64().unwrap() >= 2);
    }
    assert_eq!(v["summary"]["successes"], 4);
    assert!(v["summary"]["planning_ms_median"].as_f64().unwrap() <= v["summary"]["planning_ms_p90"].as_f64().unwrap());
}

#[test]
fn no_plan_exits_5_with_the_summary() {
    let scene = tmp("walled.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(SCENE).unwrap()).unwrap();
    v["obstacles"].as_array_mut().unwrap().push(serde_json::json!({"box": [-5, 4.0, 5, 4.4]}));
    std::fs::write(&scene, v.to_string()).unwrap();
    let out_plan = tmp("never.json");
    let (code, out, err) = funnel(&["plan", s(&scene), "-g", GEN, "--time-limit", "0.3", "-o", s(&out_plan)]);
    assert_eq!(code, 5, "{out}{err}");
    assert!(out.contains("NOT FOUND") && out.contains("time limit"), "{out}");
    assert!(!out_plan.exists());
    // With --runs the summary says there was nothing to summarise or check: no NaN medians,
    // no "all PASS" over zero plans.
    let (code, out, err) =
        funnel(&["plan", s(&scene), "-g", GEN, "--time-limit", "0.2", "--runs", "2", "--check-trials", "3"]);
    assert_eq!(code, 5, "{out}{err}");
    assert!(out.contains("success            0/2") && out.contains("no plan found in any run"), "{out}");
    assert!(out.contains("no plan to check") && !out.contains("NaN") && !out.contains("PASS"), "{out}");
}

#[test]
fn a_tampered_plan_exits_4() {
    let plan = tmp("tamper.json");
    let (code, _, err) = funnel(&["plan", SCENE, "-g", GEN, "-o", s(&plan)]);
    assert_eq!(code, 0, "{err}");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    // Move the goal away from the plan's end.
    v["scene"]["goal"] = serde_json::json!({"box": [3.0, -7.5, 4.5, -6.0]});
    std::fs::write(&plan, v.to_string()).unwrap();
    let (code, out, _) = funnel(&["check-plan", s(&plan), "--trials", "2"]);
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("PROBLEM") && out.contains("goal") && out.contains("FAIL"), "{out}");
}

#[test]
fn bad_input_is_refused_with_the_reason() {
    // An uncertified generator.
    let gen = tmp("uncertified.json");
    let mut g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(GEN).unwrap()).unwrap();
    // An honest one: its check failed, and nothing sealed it (an edited flag in a sealed file
    // is refused as an edit: tests/tampering.rs).
    g["certificate"]["sos_check_passed"] = false.into();
    g["certificate"].as_object_mut().unwrap().remove("digests");
    std::fs::write(&gen, g.to_string()).unwrap();
    let (code, _, err) = funnel(&["plan", SCENE, "-g", s(&gen)]);
    assert_eq!(code, 1);
    assert!(err.contains("not certified") && err.contains("--allow-uncertified"), "{err}");
    let (code, out, err) = funnel(&["plan", SCENE, "-g", s(&gen), "--allow-uncertified"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("certified         NO"), "{out}");
    // A start inside an obstacle, and a scene that is not JSON.
    let scene = tmp("bad_start.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(SCENE).unwrap()).unwrap();
    v["start"] = serde_json::json!([0.0, -3.0, 0.0, 1.0]);
    std::fs::write(&scene, v.to_string()).unwrap();
    let (code, _, err) = funnel(&["plan", s(&scene), "-g", GEN]);
    assert_eq!(code, 1);
    assert!(err.contains("inside obstacle 0"), "{err}");
    std::fs::write(&scene, "{\"workspace\": [0, 0, 1").unwrap();
    let (code, _, err) = funnel(&["plan", s(&scene), "-g", GEN]);
    assert_eq!(code, 1);
    assert!(err.contains("bad_start.json"), "{err}");
    // The output may not overwrite an input.
    let (code, _, err) = funnel(&["plan", SCENE, "-g", GEN, "-o", GEN]);
    assert_eq!(code, 1);
    assert!(err.contains("is the input file"), "{err}");
    // A plan file of another format.
    let other = tmp("other.json");
    std::fs::write(&other, "{\"format\": \"funnelgen.plan/9\"}").unwrap();
    let (code, _, err) = funnel(&["check-plan", s(&other)]);
    assert_eq!(code, 1);
    assert!(err.contains("funnelgen.plan/9"), "{err}");
}

#[test]
fn a_plan_in_space_is_checked_with_the_same_report_and_exit_codes() {
    use funnel_rrt::scene::{AnyScene, Obstacle3, Shape3};
    use funnel_rrt::{plan, PlannerOptions, Problem, ProblemOptions};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("examples/scenes/robots/quadrotor_forest3d.json")).unwrap();
    let AnyScene::Spatial(scene) = AnyScene::from_json(&text).unwrap() else { panic!("a 3D scene") };
    let g = funnel_core::FunnelGenerator::load(&root.join("tests/fixtures/robots/quadrotor.json")).unwrap();
    let problem = Problem::new(scene, vec![g], ProblemOptions::default()).unwrap();
    let mut p = plan(&problem, &PlannerOptions { seed: 10, ..Default::default() }).unwrap().plan.unwrap();
    let file = tmp("quadrotor3d.json");
    p.save(&file).unwrap();
    let (code, out, err) = funnel(&["check-plan", s(&file), "--trials", "20"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("funnel escapes    0") && out.contains("collisions        0") && out.contains("PASS"),
        "{out}"
    );
    let (code, out, err) = funnel(&["check-plan", s(&file), "--trials", "4", "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("\"passed\": true"), "{out}");
    // The pictures are the plane's: refused before any run, naming why.
    let svg = tmp("quadrotor3d.svg");
    let (code, _, err) = funnel(&["check-plan", s(&file), "--svg", s(&svg)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("in space") && !svg.exists(), "{err}");
    // A sphere on the reference: the check fails, exit 4, the obstacle named.
    let s0 = &p.segments[p.segments.len() / 2];
    let x = &s0.states[s0.states.len() / 2];
    let centre = [x[0], x[1], x[2]];
    p.scene.obstacles.push(Obstacle3 { shape: Shape3::Sphere { center: centre, radius: 0.3 }, time_window: None });
    p.save(&file).unwrap();
    let (code, out, _) = funnel(&["check-plan", s(&file), "--trials", "2"]);
    assert_eq!(code, 4, "{out}");
    let named = format!("meets obstacle {}", p.scene.obstacles.len() - 1);
    assert!(out.contains(&named) && out.contains("FAIL"), "{out}");
}
