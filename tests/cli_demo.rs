//! `funnel demo` and `funnel synth` end to end: the demo writes a certified, verified
//! generator; a spec without a certificate exits with code 3 and writes nothing.

mod common;
use common::funnel;

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp_in("demo", name)
}

#[test]
fn demo_writes_a_certified_verified_generator_and_a_checked_plan() {
    let out = tmp("pendulum.json");
    // The vehicle generator of the fixtures was made from the built-in spec: the demo reuses it
    // instead of synthesising for half a minute (and synthesises if the spec has changed).
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/bicycle.json"), tmp("bicycle.json")).unwrap();
    let (code, stdout, err) = funnel(&["demo", "--trials", "200", "--plan-trials", "20", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(stdout.contains("synthesis summary") && stdout.contains("PASS"), "{stdout}");
    let g = funnel_core::FunnelGenerator::load(&out).unwrap();
    assert!(g.certificate.is_certified(), "{:?}", g.certificate);
    assert!(g.certificate.sos_check_passed && g.certificate.gamma.unwrap() < 0.0);
    let mc = g.certificate.monte_carlo.as_ref().unwrap();
    assert_eq!((mc.trials, mc.funnel_escapes, mc.tracking_escapes), (200, 0, 0));
    // The certified u_r bound is a real region, not the nominal point.
    let u = g.region.bounds().iter().find(|b| b.name == "u_r").unwrap();
    assert!(u.upper.eval(0.0) > 0.5, "{:?}", u);
    // The vehicle part: a plan that passed its check, with its pictures.
    assert!(stdout.contains("reusing") || stdout.contains("wrote"), "{stdout}");
    let plan = funnel_rrt::Plan::load(&tmp("reach_avoid.plan.json")).unwrap();
    assert_eq!(plan.system, "bicycle");
    for f in ["reach_avoid.svg", "reach_avoid.mcap"] {
        assert!(std::fs::metadata(tmp(f)).unwrap().len() > 1000, "{f}");
    }
    assert!(stdout.matches("PASS").count() >= 2, "{stdout}");
    // The flying robot: the quadrotor certified and verified, planned through its 3D forest,
    // the plan checked (a PASS of its own) and drawn.
    let q = funnel_core::FunnelGenerator::load(&tmp("quadrotor.json")).unwrap();
    assert!(q.certificate.is_certified() && q.state_vars.len() == 6, "{:?}", q.certificate);
    let mc = q.certificate.monte_carlo.as_ref().unwrap();
    assert_eq!((mc.trials, mc.funnel_escapes, mc.tracking_escapes), (200, 0, 0));
    for f in ["quadrotor_forest3d.svg", "quadrotor_forest3d.mcap"] {
        assert!(std::fs::metadata(tmp(f)).unwrap().len() > 10_000, "{f}");
    }
    let flying = match funnel_rrt::AnyPlan::load(&tmp("quadrotor_forest3d.plan.json")).unwrap() {
        funnel_rrt::AnyPlan::Spatial(p) => p,
        funnel_rrt::AnyPlan::Planar(_) => panic!("the flying plan is planar"),
    };
    assert_eq!(flying.system, q.system.name);
    let after_step4 = &stdout[stdout.find("demo 4/4").expect("step 4 runs")..];
    assert!(after_step4.contains("plan found") && after_step4.matches("PASS").count() >= 2, "{stdout}");
}

#[test]
fn synth_without_a_certificate_exits_3_and_writes_nothing() {
    let out = tmp("none.json");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/pendulum_unrestricted.toml");
    let (code, _, err) = funnel(&["synth", spec, "-o", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no certificate"), "{err}");
    // It says how the easiest region scale failed (the unrestricted pendulum: a stall, γ > 0).
    assert!(err.contains("at the smallest p tried: ") && err.contains("γ"), "{err}");
    assert!(!out.exists());
}
