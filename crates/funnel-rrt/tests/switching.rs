//! The switch into a time-varying generator at the clock that suits it: the U-turn's joint
//! from the manoeuvring generator into the stopping one (tests/fixtures), whose funnel grows
//! with its clock, so the manoeuvring funnel fits whole at late clocks only.

use funnel_core::FunnelGenerator;
use funnel_rrt::switching::{best_switch, switch_level};
use std::path::Path;

fn fixture(f: &str) -> FunnelGenerator {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    FunnelGenerator::load(&root.join("tests/fixtures").join(f)).expect("the fixture")
}

#[test]
fn the_best_switch_into_a_time_varying_generator_searches_its_clock() {
    let (m, s) = (fixture("bicycle.json"), fixture("bicycle_stopping.json"));
    let (em, es) = (m.evaluator().unwrap(), s.evaluator().unwrap());
    // The U-turn's last waypoint: heading π, speed 0.525.
    let xr = [0.5, 0.091875, std::f64::consts::PI, 0.525];
    let at0 = switch_level(&em, 0.0, &es, 0.0, &xr).unwrap();
    assert!(at0 > 0.0 && at0 < 1.0, "at the stopping clock 0 the manoeuvring funnel pokes out: {at0}");
    let best = best_switch(&m, &em, &s, &es, &xr, 11).unwrap();
    assert_eq!(best.level, 1.0, "{best:?}");
    assert_eq!(best.t_a, 0.0, "the manoeuvring generator has no clock");
    assert!(best.t_b > 0.0 && best.t_b <= 1.0, "{best:?}");
    // The clock it names is the first on the grid where the whole funnel fits.
    assert_eq!(switch_level(&em, 0.0, &es, best.t_b, &xr).unwrap(), 1.0);
    assert!(switch_level(&em, 0.0, &es, best.t_b - 0.1, &xr).unwrap() < 1.0, "{best:?}");
    // With one clock only (the grid's start) the best is the level at clock 0.
    let one = best_switch(&m, &em, &s, &es, &xr, 1).unwrap();
    assert_eq!((one.level, one.t_b), (at0, 0.0));
}

#[test]
fn a_switch_into_a_quartic_funnel_is_refused_and_out_of_one_is_judged_by_its_outer_ellipse() {
    // The same pendulum task, V̂ quadratic and V̂ quartic in e (both θ_r ≤ 0.5, u_r ≤ 0.738).
    let (quadratic, quartic) = (fixture("pendulum_theta05.json"), fixture("pendulum_theta05_quartic.json"));
    let (eq, e4) = (quadratic.evaluator().unwrap(), quartic.evaluator().unwrap());
    let xr = [0.0, 0.0];
    // Into the quartic one: its projection is only an outer bound of its funnel, so no
    // inclusion in it can be shown this way.
    let m = switch_level(&eq, 0.0, &e4, 0.0, &xr).unwrap_err().to_string();
    assert!(m.contains("degree 3 or 4"), "{m}");
    // Out of it: its outer ellipse inside the quadratic funnel is sufficient; the level is
    // whatever the two shapes give, and it is never more than the whole funnel.
    let level = switch_level(&e4, 0.0, &eq, 0.0, &xr).unwrap();
    assert!((0.0..=1.0).contains(&level), "{level}");
}
