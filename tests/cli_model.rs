//! `funnel model` end to end: the JSON contract and every bad-input case we know of, through
//! the real binary (exit code, message, no panic).

mod common;
use common::funnel;

#[test]
fn model_json_has_the_documented_shape() {
    let (code, out, err) = funnel(&["model", "pendulum", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["error_vars"], serde_json::json!(["e_theta", "e_omega"]));
    let dyns = v["dynamics"].as_array().unwrap();
    assert_eq!(dyns.len(), 2);
    // Each entry is a polynomial in its JSON form, `{"vars": [...], "terms": [[[exponents], coefficient], ...]}`.
    let p: funnel_core::Polynomial = serde_json::from_value(dyns[1].clone()).unwrap();
    assert_eq!(p.coefficient_of(&[("u", 1)]), 1.0);
    assert_eq!(p.coefficient_of(&[("u_r", 1)]), -1.0);
    // One Taylor remainder for sin(θ_r + e_θ) over |θ_r + e_θ| ≤ 0.7 at degree 3:
    // |x⁵/5!| ≤ 0.7⁵/120 = 1.4006e-3.
    let rem = v["remainders"].as_array().unwrap();
    assert_eq!(rem.len(), 1);
    let hi = rem[0]["bounds"][1].as_f64().unwrap();
    assert!(hi >= 0.7f64.powi(5) / 120.0 && hi < 1.01 * 0.7f64.powi(5) / 120.0, "{hi}");
}

#[test]
fn flags_override_the_spec_domain() {
    let (code, out, err) =
        funnel(&["model", "pendulum", "--region", "theta_r=-0.1:0.1", "--tracking", "theta=-0.1:0.1", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let hi = v["remainders"][0]["bounds"][1].as_f64().unwrap();
    assert!(hi < 0.2f64.powi(5) / 120.0 * 1.01, "narrower domain, smaller remainder: {hi}");
    let (code, _, err) = funnel(&["model", "bicycle", "--region", "v_r=0.5:2.5"]);
    assert_eq!(code, 0, "{err}");
}

const GOOD: &str = r#"
[system]
name = "toy"
states = ["theta", "omega"]
inputs = ["u"]
disturbances = []
error = "difference"
[system.dynamics]
theta = "omega - 0.2*sin(theta)"
omega = "sin(theta) + u"
[system.bounds]
u = [-1.15, 1.15]
[reference]
states = ["theta_r", "omega_r"]
inputs = ["u_r"]
[reference.dynamics]
theta_r = "omega_r"
omega_r = "u_r"
"#;

fn run_spec(text: &str, extra: &[&str]) -> (i32, String) {
    let dir = std::env::temp_dir().join(format!("funnel-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("spec-{:x}.toml", fxhash(text)));
    std::fs::write(&path, text).unwrap();
    let mut args = vec!["model", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, _, err) = funnel(&args);
    (code, err)
}

fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

#[test]
fn bad_specs_give_clear_errors_and_never_panic() {
    let domain = ["--region", "theta_r=-0.5:0.5", "--tracking", "theta=-0.2:0.2"];
    let (code, err) = run_spec(GOOD, &domain);
    assert_eq!(code, 0, "the good spec works: {err}");
    let cases: Vec<(String, &str)> = vec![
        (GOOD.replace("sin(theta) + u", "sin(theta) + * u"), "omega"),
        (GOOD.replace("sin(theta) + u", "sin(theta) + q"), "`q`"),
        (GOOD.replace("omega = \"sin(theta) + u\"\n", ""), "omega"),
        (GOOD.replace("sin(theta) + u", "sin(theta) + u/theta"), "division"),
        (GOOD.replace("u = [-1.15, 1.15]", "u = [nan, 1.15]"), "`u`"),
        (GOOD.replace("u = [-1.15, 1.15]", "u = [1.15, -1.15]"), "`u`"),
        (GOOD.replace("[system.dynamics]", "[system.dynamics"), "TOML"),
    ];
    for (text, why) in cases {
        let (code, err) = run_spec(&text, &domain);
        assert_eq!(code, 1, "{why}: {err}");
        assert!(err.contains(why), "expected `{why}` in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // An empty box on the command line, NaN bound, unknown domain variable, missing bound.
    for (flags, why) in [
        (vec!["--region", "theta_r=0.5:-0.5"], "theta_r"),
        (vec!["--region", "theta_r=nan:0.5"], "theta_r"),
        (vec!["--region", "zeta=0:1"], "zeta"),
        (vec![], "theta_r"),
    ] {
        let mut f = flags.clone();
        f.extend_from_slice(&["--tracking", "theta=-0.2:0.2"]);
        let (code, err) = run_spec(GOOD, &f);
        assert_eq!(code, 1, "{why}: {err}");
        assert!(err.contains(why), "expected `{why}` in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = funnel(&["model", "/no/such/spec.toml"]);
    assert_eq!(code, 1);
    assert!(err.contains("/no/such/spec.toml"), "{err}");
}
