//! The example robots of `examples/robots/`, each as a user brings it: a spec with problem data
//! only, synthesised by `funnel synth`, verified, and planned by `funnel plan` in a slalom and a
//! forest, the plans passed by `funnel check-plan`. The committed generators of
//! `tests/fixtures/robots/` (which the benchmarks and the guide use) are re-derived here.
//!
//! Run: `cargo test --release --test robots`.

mod common;

use common::{funnel, tmp_in};
use funnel_core::FunnelGenerator;
use std::path::Path;

/// Every robot's region bound, `(name, lo, hi)`.
fn region(g: &FunnelGenerator) -> Vec<(String, f64, f64)> {
    g.region.bounds().iter().map(|b| (b.name.clone(), b.lower.eval(0.0), b.upper.eval(0.0))).collect()
}

fn load(path: &Path) -> FunnelGenerator {
    FunnelGenerator::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The JSON `funnel` printed on stdout.
fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

/// `funnel synth` of the robot's spec alone gives the committed generator's region (within the
/// bisection's tolerance, 0.005 of the expanded range); the generator passes `funnel verify`.
fn synthesise_and_verify(name: &str) {
    let spec = format!("examples/robots/{name}.toml");
    let out = tmp_in("robots", &format!("{name}.json"));
    let (code, stdout, stderr) = funnel(&["synth", &spec, "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "funnel synth {spec}:\n{stdout}\n{stderr}");
    assert!(stdout.contains("frame ") && stdout.contains("recognised from the dynamics"), "{stdout}");
    let fresh = load(&out);
    let committed = load(Path::new(&format!("tests/fixtures/robots/{name}.json")));
    let (a, b) = (region(&fresh), region(&committed));
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for ((n, lo, hi), (m, lo2, hi2)) in a.iter().zip(&b) {
        assert_eq!(n, m);
        let tol = 5e-3 * (1.0 + hi2 - lo2);
        assert!((lo - lo2).abs() <= tol && (hi - hi2).abs() <= tol, "{n}: [{lo}, {hi}] vs committed [{lo2}, {hi2}]");
    }
    assert!(fresh.certificate.is_certified(), "{name}: not certified");
    let (code, stdout, stderr) = funnel(&["verify", out.to_str().unwrap(), "--trials", "300"]);
    assert_eq!(code, 0, "funnel verify {name}:\n{stdout}\n{stderr}");
    assert!(stdout.contains("PASS"), "{stdout}");
}

/// `funnel plan --runs 20 --json` plans every seed in both scenes; a plan of each passes
/// `funnel check-plan --trials 200`, and its SVG and MCAP are written.
fn plan_and_check(name: &str) {
    let generator = format!("tests/fixtures/robots/{name}.json");
    for kind in ["slalom", "forest"] {
        let scene = format!("examples/scenes/robots/{name}_{kind}.json");
        let (code, stdout, stderr) = funnel(&["plan", &scene, "-g", &generator, "--runs", "20", "--json"]);
        assert_eq!(code, 0, "funnel plan {scene} --runs 20:\n{stdout}\n{stderr}");
        let v = json(&stdout);
        assert_eq!(v["summary"]["successes"], 20, "{scene}: {}", v["summary"]);
        let plan = tmp_in("robots", &format!("{name}_{kind}.plan.json"));
        let svg = tmp_in("robots", &format!("{name}_{kind}.svg"));
        let mcap = tmp_in("robots", &format!("{name}_{kind}.mcap"));
        let (code, stdout, stderr) = funnel(&[
            "plan",
            &scene,
            "-g",
            &generator,
            "--seed",
            "2",
            "-o",
            plan.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
            "--mcap",
            mcap.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "funnel plan {scene}:\n{stdout}\n{stderr}");
        assert!(std::fs::metadata(&svg).unwrap().len() > 1000 && std::fs::metadata(&mcap).unwrap().len() > 1000);
        let (code, stdout, stderr) = funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "200"]);
        assert_eq!(code, 0, "funnel check-plan {}:\n{stdout}\n{stderr}", plan.display());
        assert!(stdout.contains("PASS") && stdout.contains("funnel escapes    0"), "{stdout}");
    }
}

#[test]
fn the_unicycle_with_heading_from_x_synthesises_plans_and_checks() {
    synthesise_and_verify("unicycle");
    plan_and_check("unicycle");
}

#[test]
fn the_unicycle_with_heading_from_y_synthesises_plans_and_checks() {
    synthesise_and_verify("unicycle_y");
    plan_and_check("unicycle_y");
}

#[test]
fn the_point_robot_synthesises_plans_and_checks() {
    synthesise_and_verify("point_robot");
    plan_and_check("point_robot");
}

#[test]
fn the_car_with_a_steering_angle_synthesises_plans_and_checks() {
    synthesise_and_verify("steering_car");
    plan_and_check("steering_car");
}

#[test]
fn the_flying_robots_synthesise_and_verify() {
    // A quadrotor (a 3D double integrator with drag and gusts, 6 states) and a Dubins airplane
    // (heading from +x, height, airspeed, crosswind; 5 states), each from problem data only.
    synthesise_and_verify("quadrotor");
    synthesise_and_verify("airplane");
}

#[test]
fn both_heading_conventions_certify_the_same_funnel() {
    let x = load(Path::new("tests/fixtures/robots/unicycle.json"));
    let y = load(Path::new("tests/fixtures/robots/unicycle_y.json"));
    // The same curvature range (the issue asks within 5 %; the error dynamics are equal, so
    // the programs are the same and so are the results).
    let k = |g: &FunnelGenerator| region(g).into_iter().find(|(n, _, _)| n == "k_r").expect("k_r bounded").2;
    assert!((k(&x) - k(&y)).abs() <= 0.05 * k(&x), "{} vs {}", k(&x), k(&y));
    assert_eq!(x.v, y.v, "V̂ differs");
    assert_eq!(x.certificate.gamma, y.certificate.gamma);
}

#[test]
fn the_same_robot_with_its_states_reordered_plans_with_no_change() {
    // The unicycle with its states as (s, psi, py, px): the frame is recognised from the
    // dynamics, the error map reorders itself, the planner finds the position and heading.
    let spec = std::fs::read_to_string("examples/robots/unicycle.toml").unwrap();
    let reordered = spec
        .replace(r#"states = ["px", "py", "psi", "s"]"#, r#"states = ["s", "psi", "py", "px"]"#)
        .replace(r#"states = ["px_r", "py_r", "psi_r", "s_r"]"#, r#"states = ["s_r", "psi_r", "py_r", "px_r"]"#);
    assert_ne!(spec, reordered);
    let spec_path = tmp_in("robots-reordered", "unicycle_reordered.toml");
    std::fs::write(&spec_path, reordered).unwrap();
    let generator = tmp_in("robots-reordered", "unicycle_reordered.json");
    let (code, stdout, stderr) =
        funnel(&["synth", spec_path.to_str().unwrap(), "-o", generator.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let v = json(&stdout);
    assert!(v["frame"].as_str().unwrap().contains("position (px, py); heading psi"), "{}", v["frame"]);
    let committed = load(Path::new("tests/fixtures/robots/unicycle.json"));
    assert_eq!(region(&load(&generator)), region(&committed));
    // The slalom with the start written in the new order.
    let mut scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("examples/scenes/robots/unicycle_slalom.json").unwrap()).unwrap();
    let s = scene["start"].as_array().unwrap().clone();
    scene["start"] = serde_json::json!([s[3], s[2], s[1], s[0]]);
    let scene_path = tmp_in("robots-reordered", "slalom.json");
    std::fs::write(&scene_path, scene.to_string()).unwrap();
    let plan = tmp_in("robots-reordered", "slalom.plan.json");
    let (code, stdout, stderr) = funnel(&[
        "plan",
        scene_path.to_str().unwrap(),
        "-g",
        generator.to_str().unwrap(),
        "-o",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let (code, stdout, stderr) = funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "100"]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
}

#[test]
fn a_reference_that_cannot_be_steered_or_sampled_is_refused_with_the_reason() {
    // A unicycle whose nominal reference stands still: the synthesis says which errors no input
    // moves and what to change, instead of a solver message.
    let spec = std::fs::read_to_string("examples/robots/unicycle.toml")
        .unwrap()
        .replace("s_r = [0.5, 2.0]", "s_r = [0.0, 2.0]")
        .replace("region_expand = { k_r = [-1, 1] }", "region_expand = { k_r = [-1, 1] }\nnominal = { s_r = 0.0 }");
    let path = tmp_in("robots-refused", "standing.toml");
    std::fs::write(&path, spec).unwrap();
    let out = tmp_in("robots-refused", "standing.json");
    let (code, stdout, stderr) = funnel(&["synth", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("not stabilisable") && stderr.contains("e_cross") && stderr.contains("nominal"),
        "{stderr}"
    );
    assert!(!stderr.contains("Hamiltonian"), "{stderr}");
    // A spec whose position cannot be recognised: the error names what was found and the key.
    let spec = std::fs::read_to_string("examples/robots/unicycle.toml")
        .unwrap()
        .replace("psi = \"s*k\"", "psi = \"s*k + 0.01*px\"");
    std::fs::write(&path, spec).unwrap();
    let (code, _, stderr) = funnel(&["synth", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("depend on the position `px`"), "{stderr}");
    // The pendulum has no position: the RRT refuses it with the frame's reason.
    let scene = tmp_in("robots-refused", "pendulum_plane.json");
    std::fs::write(
        &scene,
        r#"{"workspace": [-5, -5, 5, 5], "obstacles": [], "start": [0, 0], "goal": {"box": [1, 1, 2, 2]}}"#,
    )
    .unwrap();
    let (code, _, stderr) = funnel(&["plan", scene.to_str().unwrap(), "-g", "tests/fixtures/pendulum_theta05.json"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("no position to plan in") && stderr.contains("every state enters"), "{stderr}");
}
