//! `funnel verify` end to end on generator files: a hand-certified LQR funnel of
//! the double integrator passes (exit 0, result written into the file), a wrong one fails
//! (exit 4), a file of another format version is refused (exit 1), and the write-back keeps
//! the fields of the file it does not know.

mod common;
use common::funnel;

/// The hand-certified LQR funnel of the double integrator (tests/fixtures/README.md), with
/// `V`'s terms and `β` replaced when given.
fn generator(v_terms: Option<serde_json::Value>, beta: Option<f64>) -> serde_json::Value {
    let text = include_str!("fixtures/double_integrator_lqr.json");
    let mut g: serde_json::Value = serde_json::from_str(text).unwrap();
    if let Some(t) = v_terms {
        g["V"]["terms"] = t;
    }
    if let Some(b) = beta {
        g["beta"] = b.into();
    }
    g
}

fn write(name: &str, v: &serde_json::Value) -> std::path::PathBuf {
    let p = common::tmp_in("verify", name);
    std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
    p
}

#[test]
fn a_true_funnel_passes_and_the_result_is_recorded() {
    let p = write("good.json", &generator(None, None));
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
    let p = write("bad.json", &generator(Some(serde_json::json!([[[2, 0], 1.0], [[0, 2], 0.1]])), Some(0.02)));
    let (code, out, _) = funnel(&["verify", p.to_str().unwrap(), "--trials", "50"]);
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("FAIL") && out.contains("first escape"), "{out}");
}

#[test]
fn other_format_versions_are_refused() {
    let mut g = generator(None, None);
    g["format"] = "funnelgen.generator/2".into();
    let p = write("v2.json", &g);
    let (code, _, err) = funnel(&["verify", p.to_str().unwrap(), "--trials", "5"]);
    assert_eq!(code, 1);
    assert!(err.contains("funnelgen.generator/2"), "{err}");
}

#[test]
fn the_write_back_keeps_fields_it_does_not_know() {
    let mut g = generator(None, None);
    g["x_future"] = 1.into();
    g["x_notes"] = serde_json::json!({"by": "a newer writer", "list": [1, 2.5, null]});
    g["certificate"]["x_future"] = 1.into();
    let p = write("future.json", &g);
    let (code, out, err) = funnel(&["verify", p.to_str().unwrap(), "--trials", "20"]);
    assert_eq!(code, 0, "{out}{err}");
    let saved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(saved["x_future"], 1);
    assert_eq!(saved["x_notes"], g["x_notes"]);
    assert_eq!(saved["certificate"]["x_future"], 1);
    assert_eq!(saved["certificate"]["monte_carlo"]["trials"], 20);
    assert_eq!(saved["certificate"]["monte_carlo"]["duration"], 3.0);
    // The known fields mean what they meant (polynomial terms may be written in another order).
    let before = funnel_core::FunnelGenerator::from_json(&g.to_string()).unwrap();
    let mut after = funnel_core::FunnelGenerator::from_json(&saved.to_string()).unwrap();
    after.certificate.monte_carlo = None;
    assert_eq!(after, before);
}
