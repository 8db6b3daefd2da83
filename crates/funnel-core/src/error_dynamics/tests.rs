#![allow(clippy::needless_range_loop)]
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn pendulum_domain() -> NamedBox {
    NamedBox::of(&[
        ("theta", -0.2, 0.2),
        ("e_omega", -0.2, 0.2),
        ("theta_r", -0.5, 0.5),
        ("omega_r", -1.0, 1.0),
        ("u_r", -1.0, 1.0),
    ])
    .unwrap()
}

use crate::test_support::bicycle_domain;

fn sample(rng: &mut ChaCha8Rng, dom: &NamedBox, name: &str, default: (f64, f64)) -> f64 {
    let iv = dom.get(name).unwrap_or(Interval::new(default.0, default.1));
    rng.gen_range(iv.lo..=iv.hi)
}

/// At random points of the domain: every implied remainder is inside its bounds, and F with
/// the implied remainders equals the exact error derivative.
fn check_exact_and_sound(sys: &System, ed: &ErrorDynamics, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = sys.n_states();
    let mut worst_fill = 0.0f64;
    for _ in 0..2000 {
        let dom = &ed.domain;
        let e: Vec<f64> = ed.error_vars.iter().map(|v| sample(&mut rng, dom, v, (-0.3, 0.3))).collect();
        let xr: Vec<f64> = ed.ref_state_vars.iter().map(|v| sample(&mut rng, dom, v, (-7.0, 7.0))).collect();
        let ur: Vec<f64> = ed.ref_input_vars.iter().map(|v| sample(&mut rng, dom, v, (-1.0, 1.0))).collect();
        let u: Vec<f64> = ed.input_vars.iter().map(|v| sample(&mut rng, dom, v, (-1.0, 1.0))).collect();
        let d: Vec<f64> = ed.disturbance_vars.iter().map(|v| sample(&mut rng, dom, v, (0.0, 0.0))).collect();
        let w = ed.implied_remainders(sys, &e, &xr, &ur, &u, &d).unwrap();
        for (wi, r) in w.iter().zip(&ed.remainders) {
            assert!(r.bounds.contains(*wi), "{} = {wi:e} outside {:?} ({})", r.name, r.bounds, r.description);
            worst_fill = worst_fill.max(wi.abs() / r.bounds.mag());
        }
        let mut x = vec![0.0; n];
        sys.state_from_error(&e, &xr, &mut x);
        let mut exact = vec![0.0; n];
        sys.error_derivative(&x, &xr, &u, &d, &ur, &mut exact);
        let vals: Vec<f64> = e.iter().chain(&xr).chain(&ur).chain(&u).chain(&d).chain(&w).copied().collect();
        for i in 0..n {
            let fi = ed.dynamics[i].eval(&vals).unwrap();
            assert!((fi - exact[i]).abs() < 1e-12, "{}: F {fi} vs exact {}", ed.error_vars[i], exact[i]);
        }
    }
    worst_fill
}

#[test]
fn pendulum_error_dynamics() {
    let sys = System::builtin("pendulum").unwrap();
    let ed = ErrorDynamics::build(&sys, &pendulum_domain(), 3).unwrap();
    assert_eq!(ed.error_vars, ["e_theta", "e_omega"]);
    // One shared remainder for sin(theta_r + e_theta), a degree-3 model over |arg| ≤ 0.7.
    assert_eq!(ed.remainders.len(), 1, "{ed}");
    let w = &ed.remainders[0];
    assert_eq!(w.name, "w_0");
    assert!(w.bounds.mag() < 0.7f64.powi(5) / 120.0 * 1.05 && w.bounds.mag() > 0.7f64.powi(5) / 120.0 * 0.5, "{w:?}");
    // ė_θ = e_ω − 0.2 (θ_r + e_θ) + 0.2/6 (θ_r + e_θ)³ − 0.2 w_0: linear part.
    let f0 = &ed.dynamics[0];
    assert!((f0.coefficient_of(&[("e_omega", 1)]) - 1.0).abs() < 1e-15);
    assert!((f0.coefficient_of(&[("e_theta", 1)]) + 0.2).abs() < 1e-15);
    assert!((f0.coefficient_of(&[("w_0", 1)]) + 0.2).abs() < 1e-15);
    assert!(!f0.depends_on("omega_r"));
    let f1 = &ed.dynamics[1];
    assert!((f1.coefficient_of(&[("u", 1)]) - 1.0).abs() < 1e-15);
    assert!((f1.coefficient_of(&[("u_r", 1)]) + 1.0).abs() < 1e-15);
    let fill = check_exact_and_sound(&sys, &ed, 1);
    // Tight: sampled remainders reach a good part of the bound.
    assert!(fill > 0.5, "largest implied |w| is only {fill} of the bound");
    // Text and JSON.
    let text = ed.to_string();
    assert!(text.contains("d/dt e_theta") && text.contains("w_0 ∈"), "{text}");
    let json = ed.to_json();
    assert_eq!(json["error_vars"][0], "e_theta");
    assert!(json["dynamics"][0]["vars"].is_array() && json["dynamics"][0]["terms"].is_array());
    assert_eq!(json["remainders"][0]["name"], "w_0");
    assert_eq!(json["remainders"][0]["bounds"].as_array().unwrap().len(), 2);
    let back: ErrorDynamics = serde_json::from_value(json).unwrap();
    assert_eq!(back, ed);
}

#[test]
fn bicycle_error_dynamics_match_the_reference_formulas() {
    let sys = System::builtin("bicycle").unwrap();
    let ed = ErrorDynamics::build(&sys, &bicycle_domain(), 3).unwrap();
    assert_eq!(ed.error_vars, ["e_along", "e_cross", "e_theta", "e_v"]);
    for p in &ed.dynamics {
        for v in ["x_r", "y_r", "theta_r"] {
            assert!(!p.depends_on(v), "{v} in {p}");
        }
    }
    // cos e_theta, sin e_theta and one heading-term remainder per position equation.
    assert_eq!(ed.remainders.len(), 4, "{ed}");
    let heading: Vec<&Remainder> =
        ed.remainders.iter().filter(|r| matches!(r.source, RemainderSource::HeadingTerms { .. })).collect();
    assert_eq!(heading.len(), 2);
    // The slide term is bounded by |v d| ≤ 2.8·0.05 = 0.14 (sin/cos over the tracking box add a
    // few per cent of interval overestimation).
    for r in &heading {
        assert!(r.bounds.mag() >= 0.14 && r.bounds.mag() < 0.14 * 1.15, "{r:?}");
    }
    // ė_θ = (v u2 − v_r u_r2)/l and ė_v = u1 − u_r1 are exact polynomials.
    let l = 0.3;
    let f2 = &ed.dynamics[2];
    assert!((f2.coefficient_of(&[("v_r", 1), ("u2", 1)]) - 1.0 / l).abs() < 1e-12);
    assert!((f2.coefficient_of(&[("e_v", 1), ("u2", 1)]) - 1.0 / l).abs() < 1e-12);
    assert!((f2.coefficient_of(&[("v_r", 1), ("u_r2", 1)]) + 1.0 / l).abs() < 1e-12);
    assert_eq!(f2.num_terms(), 3);
    assert_eq!(ed.dynamics[3], Polynomial::var("u1") - Polynomial::var("u_r1"));
    // The exact error derivative against the bicycle's closed form, derived by hand in the
    // module docs of `error_dynamics` ("For the bicycle this gives …").
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..500 {
        let xr =
            [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0), rng.gen_range(-7.0..7.0), rng.gen_range(0.5..2.5)];
        let x = [
            xr[0] + rng.gen_range(-0.5..0.5),
            xr[1] + rng.gen_range(-0.5..0.5),
            xr[2] + rng.gen_range(-0.5..0.5),
            xr[3] + rng.gen_range(-0.5..0.5),
        ];
        let (u, ur, d) = (
            [rng.gen_range(-5.0..5.0), rng.gen_range(-1.0..1.0)],
            [rng.gen_range(-1.0..1.0), rng.gen_range(-0.6..0.6)],
            [rng.gen_range(-0.05..0.05)],
        );
        let mut e = [0.0; 4];
        sys.error(&x, &xr, &mut e);
        let mut ed_exact = [0.0; 4];
        sys.error_derivative(&x, &xr, &u, &d, &ur, &mut ed_exact);
        let (v, vr, th, thr) = (x[3], xr[3], x[2], xr[2]);
        let wr = vr * ur[1] / l;
        let want = [
            wr * e[1] + v * e[2].cos() - vr + v * d[0] * (th + thr).sin(),
            -wr * e[0] + v * e[2].sin() + v * d[0] * (th + thr).cos(),
            (v * u[1] - vr * ur[1]) / l,
            u[0] - ur[0],
        ];
        for i in 0..4 {
            assert!((ed_exact[i] - want[i]).abs() < 1e-12, "{i}: {} vs {}", ed_exact[i], want[i]);
        }
        // And against central differences of the error map along the exact flow.
        let h = 1e-6;
        let mut fx = [0.0; 4];
        let mut fr = [0.0; 4];
        sys.f(&x, &u, &d, &mut fx);
        sys.f_ref(&xr, &ur, &mut fr);
        let (mut ep, mut em) = ([0.0; 4], [0.0; 4]);
        let step = |a: &[f64; 4], da: &[f64; 4], t: f64| std::array::from_fn::<f64, 4, _>(|i| a[i] + t * da[i]);
        sys.error(&step(&x, &fx, h), &step(&xr, &fr, h), &mut ep);
        sys.error(&step(&x, &fx, -h), &step(&xr, &fr, -h), &mut em);
        for i in 0..4 {
            let fd = (ep[i] - em[i]) / (2.0 * h);
            assert!((fd - ed_exact[i]).abs() < 1e-6, "fd {i}: {fd} vs {}", ed_exact[i]);
        }
    }

    let fill = check_exact_and_sound(&sys, &ed, 2);

    assert!(fill > 0.5, "{fill}");
}

#[test]
fn planar_vehicle_is_invariant_to_reference_position_and_heading() {
    let sys = System::builtin("bicycle").unwrap();
    // The polynomial part does not change when the heading region changes.
    let base = ErrorDynamics::build(&sys, &bicycle_domain(), 3).unwrap();
    let mut dom = bicycle_domain();
    dom.set("theta_r", Interval::new(1.0, 1.5));
    dom.set("x_r", Interval::new(100.0, 200.0));
    let narrow = ErrorDynamics::build(&sys, &dom, 3).unwrap();
    for (a, b) in base.dynamics.iter().zip(&narrow.dynamics) {
        assert_eq!(a, b);
    }
    // A narrower heading range can only tighten the heading-term bounds.
    for (a, b) in base.remainders.iter().zip(&narrow.remainders) {
        assert!(a.bounds.contains_interval(&b.bounds), "{a:?} vs {b:?}");
    }
    // Exact ė at a fixed error is unchanged by shifting/rotating the reference (d = 0; with d ≠ 0
    // only the bounded heading terms change, and the implied w stays in its bounds).
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..500 {
        let e: Vec<f64> = (0..4).map(|_| rng.gen_range(-0.3..0.3)).collect();
        let vr = rng.gen_range(0.5..2.5);
        let (u, ur) = (
            [rng.gen_range(-5.0..5.0), rng.gen_range(-1.0..1.0)],
            [rng.gen_range(-1.0..1.0), rng.gen_range(-0.6..0.6)],
        );
        let mut first: Option<Vec<f64>> = None;
        for _ in 0..5 {
            let xr = [rng.gen_range(-50.0..50.0), rng.gen_range(-50.0..50.0), rng.gen_range(-10.0..10.0), vr];
            let mut x = [0.0; 4];
            sys.state_from_error(&e, &xr, &mut x);
            let mut out = vec![0.0; 4];
            sys.error_derivative(&x, &xr, &u, &[0.0], &ur, &mut out);
            match &first {
                None => first = Some(out),
                Some(f) => {
                    for i in 0..4 {
                        assert!((f[i] - out[i]).abs() < 1e-10, "{i}: {} vs {}", f[i], out[i]);
                    }
                }
            }
            let d = [rng.gen_range(-0.05..0.05)];
            let w = base.implied_remainders(&sys, &e, &xr, &ur, &u, &d).unwrap();
            for (wi, r) in w.iter().zip(&base.remainders) {
                assert!(r.bounds.contains(*wi));
            }
        }
    }
}

#[test]
fn domain_errors_name_the_variable() {
    let sys = System::builtin("pendulum").unwrap();
    let mut dom = pendulum_domain();
    dom.set("zeta", Interval::new(0.0, 1.0));
    let e = ErrorDynamics::build(&sys, &dom, 3).unwrap_err().to_string();
    assert!(e.contains("`zeta`"), "{e}");
    let dom = NamedBox::new().with("theta", -0.2, 0.2).unwrap();
    let e = ErrorDynamics::build(&sys, &dom, 3).unwrap_err().to_string();
    assert!(e.contains("`theta_r`") && e.contains("sin"), "{e}");
    let bad = NamedBox::new().with("theta", -0.2, 0.2).unwrap();
    let mut bad2 = bad.clone();
    bad2.set("theta_r", Interval::new(1.0, -1.0));
    assert!(ErrorDynamics::build(&sys, &bad2, 3).unwrap_err().to_string().contains("empty"));
    // A wide reference range falls back to sin ∈ [−1, 1].
    let mut wide = pendulum_domain();
    wide.set("theta_r", Interval::new(-10.0, 10.0));
    let ed = ErrorDynamics::build(&sys, &wide, 3).unwrap();
    assert_eq!(ed.remainders[0].bounds, Interval::new(-1.0, 1.0));
    check_exact_and_sound(&sys, &ed, 5);
    // The double integrator is polynomial: no remainders.
    let di = System::builtin("double_integrator").unwrap();
    let ed = ErrorDynamics::build(&di, &NamedBox::new(), 3).unwrap();
    assert!(ed.remainders.is_empty());
    assert_eq!(ed.dynamics[0], Polynomial::var("e_v"));
}

#[test]
fn a_huge_multiple_of_the_heading_is_refused_not_expanded() {
    // `sin(1e9·θ)` in a planar-vehicle model would expand sin(kθ_r) to degree 10⁹.
    let text = crate::system::BUILTIN_SPECS.iter().find(|(n, _)| *n == "bicycle").unwrap().1;
    let bad = text.replace("x = \"v*sin(theta) + v*cos(theta)*d\"", "x = \"v*sin(1000000000*theta) + v*cos(theta)*d\"");
    assert_ne!(bad, text, "the spec line to replace exists");
    let sys = System::from_toml_str(&bad).unwrap();
    let e = ErrorDynamics::build(&sys, &bicycle_domain(), 3).unwrap_err().to_string();
    assert!(e.contains("MAX_DEGREE"), "{e}");
}
