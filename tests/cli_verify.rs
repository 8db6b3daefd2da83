//! `funnel verify` end to end on generator files written here: a hand-certified LQR funnel of
//! the double integrator passes (exit 0, result written into the file), a wrong one fails
//! (exit 4), a file of another format version is refused (exit 1).

use std::process::Command;

/// The double integrator's LQR funnel (Q = I, R = 1): V = √3 e_x² + 2 e_x e_v + √3 e_v²,
/// K = u_r − e_x − √3 e_v, β = 0.14 ≤ 0.25/√3 so that |u| ≤ 1 inside the funnel for |u_r| ≤ 0.5.
fn generator(v_terms: serde_json::Value, beta: f64) -> serde_json::Value {
    let r3 = 3f64.sqrt();
    serde_json::json!({
        "format": "funnelgen.generator/1",
        "name": "di-lqr",
        "system": {"name": "double_integrator", "spec": ""},
        "error": "difference",
        "state_vars": ["x", "v"], "input_vars": ["u"],
        "ref_state_vars": ["x_r", "v_r"], "ref_input_vars": ["u_r"],
        "error_vars": ["e_x", "e_v"],
        "time_varying": false, "horizon": null,
        "V": {"vars": ["e_x", "e_v"], "terms": v_terms},
        "beta": beta,
        "K": [{"vars": ["u_r", "e_x", "e_v"], "terms": [[[1, 0, 0], 1.0], [[0, 1, 0], -1.0], [[0, 0, 1], -r3]]}],
        "region": {"bounds": [{"name": "v_r", "lower": [-1.0], "upper": [1.0]},
                              {"name": "u_r", "lower": [-0.5], "upper": [0.5]}], "horizon": null},
        "input_bounds": [[-1.0, 1.0]], "disturbance_bounds": [],
        "tracking_bounds": [[-0.4, 0.4], [-0.4, 0.4]]
    })
}

fn write(name: &str, v: &serde_json::Value) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("funnel-verify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
    p
}

fn funnel(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_funnel")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn a_true_funnel_passes_and_the_result_is_recorded() {
    let r3 = 3f64.sqrt();
    let p = write("good.json", &generator(serde_json::json!([[[2, 0], r3], [[1, 1], 2.0], [[0, 2], r3]]), 0.14));
    let (code, out, err) = funnel(&["verify", p.to_str().unwrap(), "--trials", "100", "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["funnel_escapes"], 0);
    assert_eq!(v["passed"], true);
    let saved = funnel_core::FunnelGenerator::load(&p).unwrap();
    let mc = saved.certificate.monte_carlo.clone().unwrap();
    assert_eq!((mc.trials, mc.funnel_escapes), (100, 0));
    // No SOS certificate in a hand-written file: never reported as certified.
    assert!(!saved.certificate.is_certified());
}

#[test]
fn a_wrong_funnel_fails_with_exit_code_4() {
    let p = write("bad.json", &generator(serde_json::json!([[[2, 0], 1.0], [[0, 2], 0.1]]), 0.02));
    let (code, out, _) = funnel(&["verify", p.to_str().unwrap(), "--trials", "50"]);
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("FAIL") && out.contains("first escape"), "{out}");
}

#[test]
fn other_format_versions_are_refused() {
    let mut g = generator(serde_json::json!([[[2, 0], 1.0]]), 0.1);
    g["format"] = "funnelgen.generator/2".into();
    let p = write("v2.json", &g);
    let (code, _, err) = funnel(&["verify", p.to_str().unwrap(), "--trials", "5"]);
    assert_eq!(code, 1);
    assert!(err.contains("funnelgen.generator/2"), "{err}");
}
