use super::*;
use crate::interval::NamedBox;
use crate::spec::ErrorMapKind;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A pendulum-shaped generator with a V̂ that depends on the reference (an off-centre ellipse
/// that moves with θ_r), to exercise every path of the evaluator.
pub(crate) fn sample_generator() -> FunnelGenerator {
    let et = Polynomial::var("e_theta");
    let eo = Polynomial::var("e_omega");
    let th = Polynomial::var("theta_r");
    let v = &(&(&(30.0 * &et.pow(2)) + &(&(8.0 * &et) * &eo)) + &(12.0 * &eo.pow(2))) + &(&(0.5 * &th) * &et) + 0.05;
    let k = &(&Polynomial::var("u_r") - &(3.0 * &et)) - &(&(2.0 * &eo) + &(&(0.1 * &th) * &et));
    let region = Region::constant(
        &NamedBox::new()
            .with("theta_r", -0.5, 0.5)
            .unwrap()
            .with("omega_r", -1.0, 1.0)
            .unwrap()
            .with("u_r", -0.7, 0.7)
            .unwrap(),
    );
    FunnelGenerator {
        format: GENERATOR_FORMAT.into(),
        name: "test".into(),
        system: SystemRef { name: "pendulum".into(), spec: String::new() },
        error: ErrorMapKind::Difference,
        state_vars: vec!["theta".into(), "omega".into()],
        input_vars: vec!["u".into()],
        ref_state_vars: vec!["theta_r".into(), "omega_r".into()],
        ref_input_vars: vec!["u_r".into()],
        error_vars: vec!["e_theta".into(), "e_omega".into()],
        disturbance_vars: vec![],
        time_varying: false,
        horizon: None,
        v,
        beta: 1.0,
        k: vec![k],
        region,
        input_bounds: vec![Interval::new(-1.15, 1.15)],
        disturbance_bounds: vec![],
        tracking_bounds: vec![Some(Interval::new(-0.2, 0.2)), Some(Interval::new(-0.2, 0.2))],
        certificate: Certificate::default(),
        extra: Default::default(),
    }
}

#[test]
fn json_round_trip_and_format_check() {
    let g = sample_generator();
    let s = g.to_json();
    let back = FunnelGenerator::from_json(&s).unwrap();
    assert_eq!(back, g);
    let other = s.replace(GENERATOR_FORMAT, "funnelgen.generator/9");
    let e = FunnelGenerator::from_json(&other).unwrap_err().to_string();
    assert!(e.contains("funnelgen.generator/9"), "{e}");
    assert!(FunnelGenerator::from_json("{").unwrap_err().to_string().contains("JSON"));
    let unknown_map = s.replace("\"difference\"", "\"polar\"");
    let e = FunnelGenerator::from_json(&unknown_map).unwrap_err().to_string();
    assert!(e.contains("polar"), "{e}");
}

#[test]
fn inconsistent_generators_are_rejected_naming_the_problem() {
    let mut g = sample_generator();
    g.k.push(Polynomial::zero());
    assert!(g.validate().unwrap_err().to_string().contains("2 polynomials for 1 inputs"));
    let mut g = sample_generator();
    g.v = &g.v + &Polynomial::var("theta");
    assert!(g.validate().unwrap_err().to_string().contains("`theta`"));
    let mut g = sample_generator();
    g.region = Region::constant(&NamedBox::new().with("theta_r", -0.5, 0.5).unwrap());
    assert!(g.validate().unwrap_err().to_string().contains("reference input `u_r`"));
    let mut g = sample_generator();
    g.region = Region::constant(&NamedBox::new().with("u_r", -0.5, 0.5).unwrap().with("v_r", 0.0, 1.0).unwrap());
    assert!(g.validate().unwrap_err().to_string().contains("`v_r`"));
    let mut g = sample_generator();
    g.beta = f64::NAN;
    assert!(g.validate().unwrap_err().to_string().contains("beta"));
    let mut g = sample_generator();
    g.v = &g.v * &Polynomial::var("t");
    assert!(g.validate().unwrap_err().to_string().contains("depends on t"));
}

#[test]
fn evaluator_matches_the_polynomials() {
    let g = sample_generator();
    let ev = g.evaluator().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..100 {
        let e = [rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3)];
        let xr = [rng.gen_range(-0.5..0.5), rng.gen_range(-1.0..1.0)];
        let ur = [rng.gen_range(-0.7..0.7)];
        let named = [("e_theta", e[0]), ("e_omega", e[1]), ("theta_r", xr[0]), ("omega_r", xr[1]), ("u_r", ur[0])];
        let v = g.v.eval_named(&named).unwrap();
        assert!((ev.value(0.0, &e, &xr).unwrap() - v).abs() < 1e-12);
        assert_eq!(ev.contains_error(0.0, &e, &xr).unwrap(), v <= 1.0);
        let mut u = [0.0];
        ev.feedback(0.0, &e, &xr, &ur, &mut u).unwrap();
        assert!((u[0] - g.k[0].eval_named(&named).unwrap()).abs() < 1e-12);
    }
    assert!(ev.value(0.0, &[0.0], &[0.0, 0.0]).is_err(), "wrong dimension is an error, not a panic");
}

#[test]
fn a_funnel_of_the_errors_alone_takes_the_fixed_form_path_with_the_same_values() {
    // The sample's V̂ depends on θ_r: the general path. Without that term: the fixed form.
    let moving = sample_generator();
    assert!(moving.evaluator().unwrap().fixed.is_none());
    let mut g = sample_generator();
    let (et, eo) = (Polynomial::var("e_theta"), Polynomial::var("e_omega"));
    g.v = &(&(&(30.0 * &et.pow(2)) + &(&(8.0 * &et) * &eo)) + &(12.0 * &eo.pow(2))) + &(&(0.4 * &eo) + 0.05);
    let ev = g.evaluator().unwrap();
    assert!(ev.fixed.is_some());
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..100 {
        let e = [rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3)];
        let xr = [rng.gen_range(-0.5..0.5), rng.gen_range(-1.0..1.0)];
        let v = g.v.eval_named(&[("e_theta", e[0]), ("e_omega", e[1])]).unwrap();
        // Both sum the same five products; they may differ in the order of the additions.
        assert!((ev.value(0.0, &e, &xr).unwrap() - v).abs() <= 1e-14 * (1.0 + v.abs()));
    }
    assert!(ev.value(0.0, &[0.0], &[0.0, 0.0]).is_err(), "wrong dimension is still an error");
}

/// Point on the boundary `V̂ = β` along direction `w` from the centre, by bisection.
fn boundary_point(ev: &FunnelEvaluator, xr: &[f64], c: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..80 {
        let m = 0.5 * (lo + hi);
        let e = [c[0] + m * w[0], c[1] + m * w[1]];
        if ev.value(0.0, &e, xr).unwrap() <= ev.beta() {
            lo = m;
        } else {
            hi = m;
        }
    }
    [c[0] + lo * w[0], c[1] + lo * w[1]]
}

#[test]
fn projection_is_the_exact_outer_ellipse() {
    let g = sample_generator();
    let ev = g.evaluator().unwrap();
    let xr = [0.4, 0.3];
    // Full 2-D cross-section: the projected ellipse must coincide with the level set.
    let ell = ev.project(0.0, &xr, &[0, 1]).unwrap();
    let c = [ell.center[0], ell.center[1]];
    assert!(ev.value(0.0, &c, &xr).unwrap() < 1.0, "centre is inside");
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut max_e0: f64 = f64::NEG_INFINITY;
    for _ in 0..4000 {
        let a: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let p = boundary_point(&ev, &xr, &c, &[a.cos(), a.sin()]);
        // Boundary of V̂ ≤ β is the boundary of the ellipse: (p−c)ᵀΣ⁻¹(p−c) = 1.
        let d = DVector::from_column_slice(&p) - &ell.center;
        let q = d.dot(&(ell.shape.clone().try_inverse().unwrap() * &d));
        assert!((q - 1.0).abs() < 1e-9, "q = {q}");
        max_e0 = max_e0.max(p[0]);
    }
    // 1-D projection onto e_theta: the interval c ± √Σ₀₀ is the extent of the level set.
    let proj = ev.project(0.0, &xr, &[0]).unwrap();
    let hi = proj.center[0] + proj.shape[(0, 0)].sqrt();
    assert!(max_e0 <= hi + 1e-9 && max_e0 > hi - 1e-4, "sampled max {max_e0} vs exact {hi}");
    assert!(ev.project(0.0, &xr, &[2]).is_err());
}

#[test]
fn state_membership_and_world_ellipses() {
    let g = sample_generator();
    let ev = g.evaluator().unwrap();
    let pendulum = crate::system::System::builtin("pendulum").unwrap();
    let xr = [0.2, 0.1];
    assert!(ev.contains_state(&pendulum, 0.0, &[0.2, 0.1], &xr).unwrap());
    assert!(!ev.contains_state(&pendulum, 0.0, &[0.6, 0.1], &xr).unwrap());
    assert!(ev.contains_state(&pendulum, 0.0, &[0.6], &xr).is_err());
    let w = ev.world_ellipse(&pendulum, 0.0, &xr, &[0]).unwrap();
    let p = ev.project(0.0, &xr, &[0]).unwrap();
    assert!((w.center[0] - (p.center[0] + 0.2)).abs() < 1e-15);

    // A vehicle funnel V = 4 e_along² + 25 e_cross² + e_θ² + e_v²: a world ellipse with
    // semi-axes 1/2 along the heading and 1/5 across it, whatever the heading.
    let bicycle = crate::system::System::builtin("bicycle").unwrap();
    let sq = |n: &str, c: f64| c * &Polynomial::var(n).pow(2);
    let mut vg = g.clone();
    vg.error = ErrorMapKind::PlanarVehicle;
    vg.state_vars = bicycle.states.clone();
    vg.input_vars = bicycle.inputs.clone();
    vg.ref_state_vars = bicycle.reference.states.clone();
    vg.ref_input_vars = bicycle.reference.inputs.clone();
    vg.error_vars = bicycle.error_vars();
    vg.v = &(&sq("e_along", 4.0) + &sq("e_cross", 25.0)) + &(&sq("e_theta", 1.0) + &sq("e_v", 1.0));
    vg.k = vec![Polynomial::zero(), Polynomial::zero()];
    vg.input_bounds = bicycle.input_bounds.clone();
    vg.tracking_bounds = vec![None; 4];
    vg.region = Region::constant(&NamedBox::new().with("u_r1", -1.0, 1.0).unwrap().with("u_r2", -0.6, 0.6).unwrap());
    let vev = vg.evaluator().unwrap();
    for heading in [0.0, 0.7, -2.5] {
        let xr = [1.0, -2.0, heading, 1.5];
        let el = vev.world_ellipse(&bicycle, 0.0, &xr, &[0, 1]).unwrap();
        assert!((el.center[0] - 1.0).abs() < 1e-12 && (el.center[1] + 2.0).abs() < 1e-12);
        let axes = el.semi_axes();
        assert!((axes[0] - 0.2).abs() < 1e-12 && (axes[1] - 0.5).abs() < 1e-12, "{axes:?}");
        // The long axis points along the heading (sin θ, cos θ).
        let inside = [1.0 + 0.49 * heading.sin(), -2.0 + 0.49 * heading.cos(), heading, 1.5];
        assert!(vev.contains_state(&bicycle, 0.0, &inside, &xr).unwrap());
        let outside = [1.0 + 0.51 * heading.sin(), -2.0 + 0.51 * heading.cos(), heading, 1.5];
        assert!(!vev.contains_state(&bicycle, 0.0, &outside, &xr).unwrap());
        assert!(el.contains(&[inside[0], inside[1]]) && !el.contains(&[outside[0], outside[1]]));
    }
    assert!(vev.world_ellipse(&bicycle, 0.0, &[0.0, 0.0, 0.0, 1.0], &[0, 2]).is_err());
}

#[test]
fn unknown_fields_survive_a_load_and_save() {
    let mut g = sample_generator();
    g.certificate.monte_carlo = Some(MonteCarloResult {
        trials: 3,
        funnel_escapes: 0,
        tracking_escapes: 0,
        seed: 1,
        max_level: 0.5,
        duration: Some(3.0),
        extra: Default::default(),
    });
    let mut raw: serde_json::Value = serde_json::from_str(&g.to_json()).unwrap();
    raw["x_future"] = serde_json::json!({"a": [1, 2.5]});
    raw["certificate"]["x_future"] = 1.into();
    raw["certificate"]["monte_carlo"]["x_threads"] = 8.into();
    let back = FunnelGenerator::from_json(&raw.to_string()).unwrap();
    assert_eq!(back.extra["x_future"], serde_json::json!({"a": [1, 2.5]}));
    assert_eq!(back.certificate.extra["x_future"], 1);
    assert_eq!(back.certificate.monte_carlo.as_ref().unwrap().extra["x_threads"], 8);
    let again: serde_json::Value = serde_json::from_str(&back.to_json()).unwrap();
    assert_eq!(again, raw, "a load and save must not drop or change any field");
}

#[test]
fn files_without_the_newer_fields_still_load() {
    // A file written before `duration` and the unknown-field maps existed.
    let mut raw: serde_json::Value = serde_json::from_str(&sample_generator().to_json()).unwrap();
    raw["certificate"]["monte_carlo"] =
        serde_json::json!({"trials": 5, "funnel_escapes": 0, "tracking_escapes": 0, "seed": 1, "max_level": 0.9});
    let g = FunnelGenerator::from_json(&raw.to_string()).unwrap();
    let mc = g.certificate.monte_carlo.unwrap();
    assert_eq!((mc.trials, mc.duration), (5, None));
    assert!(g.extra.is_empty() && mc.extra.is_empty());
}
