#![allow(clippy::needless_range_loop)]
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PENDULUM: &str = include_str!("../../../../examples/pendulum.toml");

fn examples_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

#[test]
fn builtins_match_the_paper_formulas() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let p = System::builtin("pendulum").unwrap();
    let b = System::builtin("bicycle").unwrap();
    let di = System::builtin("double_integrator").unwrap();
    assert_eq!(p.input_bounds, vec![Interval::new(-1.15, 1.15)]);
    assert_eq!(b.input_bounds, vec![Interval::new(-5.0, 5.0), Interval::new(-1.0, 1.0)]);
    assert_eq!(b.disturbance_bounds, vec![Interval::new(-0.05, 0.05)]);
    assert_eq!(b.error_map, ErrorMapKind::PlanarVehicle);
    assert_eq!(b.error_vars(), ["e_along", "e_cross", "e_theta", "e_v"]);
    assert_eq!(p.error_vars(), ["e_theta", "e_omega"]);
    let mut out = [0.0; 4];
    for _ in 0..200 {
        let (th, om, u) = (rng.gen_range(-4.0..4.0), rng.gen_range(-3.0..3.0), rng.gen_range(-2.0..2.0));
        p.f(&[th, om], &[u], &[], &mut out[..2]);
        assert!((out[0] - (om - 0.2 * f64::sin(th))).abs() < 1e-14);
        assert!((out[1] - (f64::sin(th) + u)).abs() < 1e-14);
        p.f_ref(&[th, om], &[u], &mut out[..2]);
        assert_eq!(&out[..2], &[om, u]);
        let x: [f64; 4] = std::array::from_fn(|_| rng.gen_range(-3.0..3.0));
        let (u1, u2, d) = (rng.gen_range(-5.0..5.0), rng.gen_range(-1.0..1.0), rng.gen_range(-0.05..0.05));
        b.f(&x, &[u1, u2], &[d], &mut out);
        let (th, v) = (x[2], x[3]);
        let want = [v * th.sin() + v * th.cos() * d, v * th.cos() + v * th.sin() * d, v / 0.3 * u2, u1];
        for i in 0..4 {
            assert!((out[i] - want[i]).abs() < 1e-12, "bicycle {i}");
        }
        b.f_ref(&x, &[u1, u2], &mut out);
        let want = [v * th.sin(), v * th.cos(), v / 0.3 * u2, u1];
        for i in 0..4 {
            assert!((out[i] - want[i]).abs() < 1e-12, "bicycle ref {i}");
        }
        di.f(&[x[0], x[1]], &[u1], &[], &mut out[..2]);
        assert_eq!(&out[..2], &[x[1], u1]);
    }
}

#[test]
fn builtins_and_example_specs_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for name in System::builtin_names() {
        let builtin = System::builtin(name).unwrap();
        let path = examples_dir().join(format!("{name}.toml"));
        let spec = System::load(path.to_str().unwrap()).unwrap();
        assert_eq!(builtin.states, spec.states);
        assert_eq!(builtin.input_bounds, spec.input_bounds);
        let n = builtin.n_states();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        for _ in 0..100 {
            let x: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let u: Vec<f64> = (0..builtin.n_inputs()).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let d: Vec<f64> = (0..builtin.n_disturbances()).map(|_| rng.gen_range(-0.05..0.05)).collect();
            builtin.f(&x, &u, &d, &mut a);
            spec.f(&x, &u, &d, &mut b);
            assert_eq!(a, b, "{name}");
        }
    }
    // Other top-level tables are kept raw.
    let p = System::builtin("pendulum").unwrap();
    assert!(p.spec.extra.contains_key("synthesis"));
    let dom = p.spec.synthesis_domain().unwrap().unwrap();
    assert_eq!(dom.get("theta"), Some(Interval::new(-0.2, 0.2)));
    assert_eq!(dom.get("u_r"), Some(Interval::new(-1.0, 1.0)));
}

#[test]
fn error_map_round_trips() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for name in ["pendulum", "bicycle"] {
        let s = System::builtin(name).unwrap();
        let n = s.n_states();
        let (mut e, mut x2) = (vec![0.0; n], vec![0.0; n]);
        for _ in 0..100 {
            let x: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let xr: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            s.error(&x, &xr, &mut e);
            s.state_from_error(&e, &xr, &mut x2);
            for i in 0..n {
                let diff = if name == "bicycle" && i == 2 { wrap_angle(x2[i] - x[i]) } else { x2[i] - x[i] };
                assert!(diff.abs() < 1e-12, "{name} {i}");
            }
        }
    }
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
}

fn spec_error(text: &str) -> String {
    match System::from_toml_str(text) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_specs_give_clear_errors() {
    let cases: Vec<(String, &[&str])> = vec![
        (PENDULUM.replace("omega - 0.2*sin(theta)", "omega - 0.2*sin(theta"), &["unclosed", "`theta`", "line"]),
        (PENDULUM.replace("sin(theta) + u", "sin(theta) + w"), &["unknown variable `w`", "`omega`"]),
        (PENDULUM.replace("omega = \"sin(theta) + u\"", ""), &["no entry for the state `omega`", "missing dynamics"]),
        (PENDULUM.replace("sin(theta) + u", "sin(theta) / omega"), &["division", "`omega`"]),
        (PENDULUM.replace("[-1.15, 1.15]", "[nan, 1.15]"), &["lower bound of `u`", "not a finite"]),
        (PENDULUM.replace("[-1.15, 1.15]", "[1.15, -1.15]"), &["empty interval for `u`"]),
        (PENDULUM.replace("u = [-1.15, 1.15]", ""), &["no entry for the input `u`"]),
        (PENDULUM.replace("error = \"difference\"", "error = \"difference\"\ncolour = 3"), &["unknown field `colour`"]),
        (
            PENDULUM.replace("inputs = [\"u_r\"]", "inputs = [\"u_r\"]\nspeed = 1"),
            &["[reference]", "unknown field `speed`"],
        ),
        (PENDULUM.replace("error = \"difference\"", "error = \"polar\""), &["polar"]),
        (PENDULUM.replace("theta_r = \"omega_r\"", "theta_r = \"omega\""), &["unknown variable `omega`"]),
        (PENDULUM.replace("[system.bounds]", "[system.bounds\n"), &["TOML syntax"]),
        (PENDULUM.replace("states = [\"theta_r\", \"omega_r\"]", "states = [\"theta_r\"]"), &["pair up"]),
        (PENDULUM.replace("inputs = [\"u\"]", "inputs = [\"u\", \"theta\"]"), &["used twice"]),
        (PENDULUM.replace("[system.bounds]", "[system.bounds]\nzeta = [0, 1]"), &["`zeta`", "not an input"]),
        (PENDULUM.replace("sin(theta) + u", "u^0.5"), &["non-negative integer"]),
        ("[reference]\nstates = []\n[reference.dynamics]\n".to_string(), &["missing table [system]"]),
    ];
    for (text, needles) in cases {
        let msg = spec_error(&text);
        for n in needles {
            assert!(msg.contains(n), "`{n}` not in: {msg}");
        }
    }
    let bike = include_str!("../../../../examples/bicycle.toml");
    let msg = spec_error(&bike.replace("u1 = \"u1\"", "").replace("v = \"u1\"", "v = \"u1 + x\""));
    assert!(msg.contains("position `x`"), "{msg}");
    let msg = spec_error(&bike.replace("v = \"u1\"", "v = \"u1 + theta\""));
    assert!(msg.contains("outside sin/cos"), "{msg}");
    assert!(System::builtin("segway").unwrap_err().to_string().contains("pendulum"));
    assert!(System::load("/nonexistent/spec.toml").unwrap_err().to_string().contains("/nonexistent/spec.toml"));
}

#[test]
fn garbage_specs_never_panic() {
    let garbage = [
        "", "[[[", "system = 3", "[system]\nname = 1", "[system]\n[reference]", "\u{0}\u{1}",
        "[system]\nname=\"a\"\nstates=[\"x\"]\nerror=\"difference\"\n[system.dynamics]\nx=\"x\"\n[reference]\nstates=[\"x\"]\n[reference.dynamics]\nx=\"x\"",
        "[system]\nname=\"a\"\nstates=[\"1x\"]\nerror=\"difference\"\n[system.dynamics]\n\"1x\"=\"1\"\n[reference]\nstates=[\"y\"]\n[reference.dynamics]\ny=\"0\"",
        "[system]\nname=\"a\"\nstates=[]\nerror=\"difference\"\n[system.dynamics]\n[reference]\nstates=[]\n[reference.dynamics]",
        "[system]\nname=\"a\"\nstates=[\"x\",\"y\"]\nerror=\"planar_vehicle\"\n[system.dynamics]\nx=\"1\"\ny=\"1\"\n[reference]\nstates=[\"a\",\"b\"]\n[reference.dynamics]\na=\"0\"\nb=\"0\"",
    ];
    for g in garbage {
        assert!(System::from_toml_str(g).is_err(), "{g}");
    }
}
