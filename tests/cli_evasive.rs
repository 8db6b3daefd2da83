//! The pendulum's evasive manoeuvre from the shell: `funnel dwell` adds certified shells to a
//! generator, `funnel plan` on a scene in state coordinates runs trajectory optimisation with
//! switching back made sound by them, and `funnel check-plan` passes the plan; without shells
//! the same sequence has no sound plan.

mod common;
use common::funnel;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("evasive", name)
}

const SCENE: &str = "examples/scenes/pendulum_evasive.json";

#[test]
fn dwell_adds_certified_shells_and_refuses_bad_levels() {
    let out = tmp("a.json");
    let (code, text, err) = funnel(&[
        "dwell",
        "tests/fixtures/pendulum_theta05.json",
        "--level",
        "0.3",
        "--box",
        "theta_r=-0.05:0.05",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("check rigorous") && text.contains("(1 shells)"), "{text}");
    let g = funnel_core::FunnelGenerator::load(&out).unwrap();
    assert_eq!(g.certificate.shells.len(), 1);
    assert!(g.certificate.shells[0].is_certified());
    // A level no shell reaches over the whole region: exit 3, the reason, the file still written
    // (with the shells that did certify: none).
    let none = tmp("none.json");
    let (code, text, _) =
        funnel(&["dwell", "tests/fixtures/pendulum_theta05.json", "--level", "0.2", "-o", none.to_str().unwrap()]);
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("no certificate") && text.contains("steady offset"), "{text}");
    // The lowest level the bisection certifies for a box: one shell, below the fixture's 0.3.
    let low = tmp("low.json");
    let (code, text, err) = funnel(&[
        "dwell",
        "tests/fixtures/pendulum_theta09.json",
        "--lowest",
        "--box",
        "theta_r=-0.1:0.1",
        "-o",
        low.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}{err}");
    let g = funnel_core::FunnelGenerator::load(&low).unwrap();
    assert!(g.certificate.shells.len() == 1 && g.certificate.shells[0].level < 0.3, "{text}");
    for (args, why) in [
        (vec!["--level", "1.2"], "(0, 1)"),
        (vec!["--level", "0.5", "--box", "q=0:1"], "not a reference variable"),
        (vec!["--level", "0.5", "--box", "theta_r=1"], "VAR=LO:HI"),
    ] {
        let mut a = vec!["dwell", "tests/fixtures/pendulum_theta05.json", "-o", none.to_str().unwrap()];
        a.extend(args);
        let (code, _, err) = funnel(&a);
        assert_eq!(code, 1, "{why}: {err}");
        assert!(err.contains(why), "{why}: {err}");
    }
}

#[test]
fn the_evasive_manoeuvre_is_planned_certified_and_checked() {
    let plan = tmp("evasive.json");
    let (code, text, err) = funnel(&[
        "plan",
        SCENE,
        "-g",
        "tests/fixtures/pendulum_theta05_dwell.json",
        "-g",
        "tests/fixtures/pendulum_theta09_dwell.json",
        "--sequence",
        "0,1,0",
        "-o",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("certified         yes") && text.matches(": sound").count() == 2, "{text}");
    let (code, text, err) = funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "200"]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("funnel escapes    0") && text.contains("result            PASS"), "{text}");
    // The picture: time across, θ up; the funnel's intervals, the obstacle, the kept runs.
    let svg = tmp("evasive.svg");
    let (code, _, err) =
        funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "40", "--svg", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let funnel_group = text.split("<g id=\"funnel\"").nth(1).unwrap().split("</g>").next().unwrap();
    assert_eq!(funnel_group.matches("<ellipse").count(), 161, "one interval per sample (160 steps)");
    assert!(text.contains("<g id=\"runs\""));
    // Without shells, the sequence has no sound schedule: exit 5.
    let (code, text, _) = funnel(&[
        "plan",
        SCENE,
        "-g",
        "tests/fixtures/pendulum_theta05.json",
        "-g",
        "tests/fixtures/pendulum_theta09.json",
        "--sequence",
        "0,1,0",
    ]);
    assert_eq!(code, 5, "{text}");
    assert!(text.contains("NO PLAN"), "{text}");
}

/// `funnel dwell --into`: the ladder of shells a switch needs, from the two funnels' shapes.
/// The θ_r ≤ 0.9 funnel pokes out of the θ_r ≤ 0.5 one by `ρ² = 4.708` (tests/fixtures), so the
/// switch back needs `V̂/β ≤ (1 − 2·10⁻⁹)/4.708 = 0.2124`; the other way `ρ² = 3.251`, 0.3076.
/// The ladders certify, go below those levels, and make the evasive manoeuvre plan certified.
#[test]
fn dwell_into_certifies_the_ladder_a_switch_needs() {
    let (a, b) = (tmp("into_a.json"), tmp("into_b.json"));
    for (from, to, bx, out, needs) in [
        ("pendulum_theta09.json", "pendulum_theta05.json", "theta_r=-0.1:0.1", &b, 0.2124),
        ("pendulum_theta05.json", "pendulum_theta09.json", "theta_r=-0.05:0.05", &a, 0.3076),
    ] {
        let (from, to) = (format!("tests/fixtures/{from}"), format!("tests/fixtures/{to}"));
        let args = ["dwell", &from, "--into", &to, "--rungs", "6", "--box", bx, "-o", out.to_str().unwrap()];
        let (code, text, err) = funnel(&args);
        assert_eq!(code, 0, "{text}{err}");
        assert!(text.contains(&format!("needs V̂/β ≤ {needs:.4}")) && text.contains("6 shells from 0.95"), "{text}");
        let g = funnel_core::FunnelGenerator::load(out).unwrap();
        let levels: Vec<f64> = g.certificate.shells.iter().map(|s| s.level).collect();
        assert_eq!(levels.len(), 6, "{text}");
        assert!(g.certificate.shells.iter().all(|s| s.is_certified() && s.is_decrease()), "{text}");
        assert!(levels.windows(2).all(|w| w[1] < w[0]), "{levels:?}");
        let lowest = levels[5];
        assert!(lowest < needs && lowest > 0.9 * needs, "{levels:?}");
    }
    let (code, text, err) =
        funnel(&["plan", SCENE, "-g", a.to_str().unwrap(), "-g", b.to_str().unwrap(), "--sequence", "0,1,0"]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("certified         yes") && text.matches(": sound").count() == 2, "{text}");
    // Into a generator of another system: a clear error, exit 1.
    let (code, _, err) = funnel(&[
        "dwell",
        "tests/fixtures/pendulum_theta05.json",
        "--into",
        "tests/fixtures/bicycle.json",
        "-o",
        a.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("a switch needs the same"), "{err}");
}

/// A funnel whose shape depends on the reference (`V̂ = eᵀ(P₀ + θ_r²P₂)e`, degree_v_ref = 2)
/// plans and checks: trajectory optimisation pads it by its reference-free outer funnel, the
/// plan keeps the generator itself, and `check-plan` passes it (levels by the real `V̂`, the
/// scene by the outer funnel). The obstacle forbids θ > 0.3 for t ∈ [3, 4].
#[test]
fn a_funnel_that_depends_on_the_reference_plans_and_checks() {
    let p = plans_and_checks("vref", "tests/fixtures/pendulum_theta05_vref.json");
    assert!(p.generators[0].v.depends_on("theta_r"), "the plan must keep the generator's own V̂");
}

#[test]
fn a_quartic_funnel_plans_and_checks() {
    // V̂ with terms of degree 4 in e: the planner pads and checks by its proved outer ellipse.
    let p = plans_and_checks("quartic", "tests/fixtures/pendulum_theta05_quartic.json");
    assert_eq!(p.generators[0].v.degree(), 4, "the plan must keep the generator's own V̂");
}

/// Plans past a box that forbids θ > 0.3 for t ∈ [3, 4] with the one generator `gen`, and
/// checks the plan with 200 closed-loop runs.
fn plans_and_checks(name: &str, gen: &str) -> funnel_rrt::plan::Plan {
    let scene = tmp(&format!("{name}_scene.json"));
    std::fs::write(
        &scene,
        r#"{"workspace": [0, -1.5, 10, 1.5], "coords": ["t", "theta"], "obstacles": [{"box": [3, 0.3, 4, 10]}],
            "start": [0, 0], "goal": {"box": [8.0, -0.25, 9.0, 0.25]}}"#,
    )
    .unwrap();
    let plan = tmp(&format!("{name}.plan.json"));
    let (code, text, err) =
        funnel(&["plan", scene.to_str().unwrap(), "-g", gen, "--sequence", "0", "-o", plan.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("certified         yes"), "{text}");
    let p = funnel_rrt::plan::Plan::load(&plan).unwrap();
    let (code, text, err) = funnel(&["check-plan", plan.to_str().unwrap(), "--trials", "200"]);
    assert_eq!(code, 0, "{text}{err}");
    assert!(text.contains("result            PASS") && text.contains("collisions        0"), "{text}");
    p
}
