//! The tampering suite: crafted edits of certified files, each of which must be refused, and
//! the untampered originals, which must pass (docs/THREAT_MODEL.md says what is proved and
//! what is assumed).
//!
//! Two kinds of attacker, for every certified field (perturbed up and down), flag, deleted
//! field and stored proof value:
//! * one who edits the file by hand: loading it refuses the edit, naming the field (the seal);
//! * one who also recomputes every digest (the seal is integrity, not authenticity): the
//!   re-derived proof does not check (`funnel_synth::proof::check_generator`).
//!
//! Plans: a generator edited inside a plan, a reference that drifts too little per step to
//! see but adds up, and the command line's `funnel check` and `check-plan` on them.
//!
//! Run: `cargo test --release --test tampering`.

mod common;

use common::{funnel, tmp_in};
use funnel_core::FunnelGenerator;
use funnel_synth::proof::{check_generator, ProofFailure};
use serde_json::Value;

/// The fixtures the suite tampers with: a time-invariant generator with shells, a quartic
/// `V̂`, a reference-dependent `V̂`, a time-varying generator with a growth shell.
const FIXTURES: &[&str] = &[
    "tests/fixtures/pendulum_theta05_dwell.json",
    "tests/fixtures/quadratic_drift_quartic.json",
    "tests/fixtures/pendulum_theta05_vref.json",
    "tests/fixtures/bicycle_accelerating.json",
];

fn text(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// An edit of a generator's JSON, by name.
type Edit = (String, Box<dyn Fn(&mut Value) -> bool>);

/// Multiplies every number under `v` by `f`; false if there was none.
fn scale(v: &mut Value, f: f64) -> bool {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap() * f;
            *v = serde_json::json!(x);
            x != 0.0
        }
        Value::Array(a) => a.iter_mut().fold(false, |acc, x| scale(x, f) | acc),
        Value::Object(o) => o.values_mut().fold(false, |acc, x| scale(x, f) | acc),
        _ => false,
    }
}

/// Multiplies the coefficients (not the exponents) of a polynomial's JSON (`{"vars", "terms":
/// [[exponents, c], …]}`) by `f`.
fn scale_polynomial(p: &mut Value, f: f64) -> bool {
    let Some(terms) = p.get_mut("terms").and_then(Value::as_array_mut) else { return false };
    let mut any = false;
    for t in terms {
        if let Some(c) = t.get_mut(1) {
            any |= scale(c, f);
        }
    }
    any
}

fn at<'a>(g: &'a mut Value, path: &[&str]) -> Option<&'a mut Value> {
    let mut v = g;
    for p in path {
        v = match p.parse::<usize>() {
            Ok(i) => v.get_mut(i)?,
            Err(_) => v.get_mut(*p)?,
        };
    }
    Some(v)
}

/// Every edit the suite makes: each certified field up and down, flags flipped, fields deleted,
/// proof values changed. An edit that does not apply to a file (no shells) returns false.
fn edits() -> Vec<Edit> {
    let mut out: Vec<Edit> = Vec::new();
    for f in [0.5, 0.99, 1.01, 2.0] {
        out.push((format!("beta ×{f}"), Box::new(move |g| scale(&mut g["beta"], f))));
        out.push((format!("V ×{f}"), Box::new(move |g| scale_polynomial(&mut g["V"], f))));
    }
    for f in [0.97, 1.03] {
        out.push((
            format!("K ×{f}"),
            Box::new(move |g| g["K"].as_array_mut().unwrap().iter_mut().fold(false, |a, k| scale_polynomial(k, f) | a)),
        ));
        out.push((format!("input_bounds ×{f}"), Box::new(move |g| scale(&mut g["input_bounds"], f))));
        out.push((format!("tracking_bounds ×{f}"), Box::new(move |g| scale(&mut g["tracking_bounds"], f))));
        out.push((format!("disturbance_bounds ×{f}"), Box::new(move |g| scale(&mut g["disturbance_bounds"], f))));
        out.push((format!("region ×{f}"), Box::new(move |g| scale(&mut g["region"]["bounds"], f))));
        out.push((format!("horizon ×{f}"), Box::new(move |g| scale(&mut g["horizon"], f))));
        out.push((
            format!("shell rate ×{f}"),
            Box::new(move |g| at(g, &["certificate", "shells", "0", "rate"]).is_some_and(|r| scale(r, f))),
        ));
        out.push((
            format!("shell level ×{f}"),
            Box::new(move |g| at(g, &["certificate", "shells", "0", "level"]).is_some_and(|r| scale(r, f))),
        ));
    }
    out.push((
        "shell rate ×10".into(),
        Box::new(|g| at(g, &["certificate", "shells", "0", "rate"]).is_some_and(|r| scale(r, 10.0))),
    ));
    out.push(("gamma ×2".into(), Box::new(|g| scale(&mut g["certificate"]["gamma"], 2.0))));
    out.push(("gamma > 0".into(), Box::new(|g| scale(&mut g["certificate"]["gamma"], -1.0))));
    out.push((
        "a dynamics constant of the embedded spec".into(),
        Box::new(|g| {
            let spec = g["system"]["spec"].as_str().unwrap().to_string();
            // Every spec has a `[dynamics]` table with numbers in it: change the first `0.` to `0.9`.
            let Some(i) = spec.find("[dynamics]") else { return false };
            let Some(j) = spec[i..].find("0.").map(|j| i + j) else { return false };
            g["system"]["spec"] = Value::String(format!("{}0.9{}", &spec[..j], &spec[j + 2..]));
            true
        }),
    ));
    out.push((
        "check → floating-point".into(),
        Box::new(|g| {
            g["certificate"]["check"] = Value::String("floating-point".into());
            true
        }),
    ));
    out.push((
        "sos_check_passed → false".into(),
        Box::new(|g| {
            g["certificate"]["sos_check_passed"] = Value::Bool(false);
            true
        }),
    ));
    out.push((
        "a Monte Carlo escape".into(),
        Box::new(|g| {
            if g["certificate"]["monte_carlo"].is_null() {
                return false;
            }
            g["certificate"]["monte_carlo"]["funnel_escapes"] = serde_json::json!(1);
            true
        }),
    ));
    for field in ["proof", "check", "gamma", "sos_margins"] {
        out.push((
            format!("certificate.{field} deleted"),
            Box::new(move |g| g["certificate"].as_object_mut().unwrap().remove(field).is_some()),
        ));
    }
    out.push((
        "shell proof deleted".into(),
        Box::new(|g| {
            at(g, &["certificate", "shells", "0"])
                .and_then(Value::as_object_mut)
                .is_some_and(|s| s.remove("proof").is_some())
        }),
    ));
    for f in [0.5, 1.5] {
        out.push((
            format!("the stored decrease values ×{f}"),
            Box::new(move |g| at(g, &["certificate", "proof", "decrease", "values"]).is_some_and(|v| scale(v, f))),
        ));
    }
    out
}

/// The edited file as an attacker who recomputes the digests leaves it (`None`: the edit does
/// not make a readable generator at all, which is a refusal too).
fn resealed(v: &Value) -> Option<FunnelGenerator> {
    let mut g = FunnelGenerator::from_json_unsealed(&v.to_string()).ok()?;
    g.seal();
    Some(g)
}

#[test]
fn the_untampered_fixtures_pass_and_every_edit_is_refused_by_the_seal_and_by_the_proof() {
    let mut refused = 0;
    for path in FIXTURES {
        let original = text(path);
        let g = FunnelGenerator::from_json(&original).unwrap_or_else(|e| panic!("{path}: {e}"));
        let r = check_generator(&g).unwrap_or_else(|e| panic!("{path} (untampered): {e}"));
        assert!(r.programs >= 2 && r.min_margin() > 0.0, "{path}: {r:?}");
        assert!(g.certificate.is_certified(), "{path}");
        for (name, edit) in edits() {
            let mut v: Value = serde_json::from_str(&original).unwrap();
            if !edit(&mut v) {
                continue;
            }
            // By hand: the seal names what changed.
            match FunnelGenerator::from_json(&v.to_string()) {
                Err(e) => {
                    let m = e.to_string();
                    assert!(
                        m.contains("differs from what was certified") || m.contains("invalid"),
                        "{path}, {name}: {m}"
                    );
                }
                Ok(_) => panic!("{path}, {name}: the edited file was read as sealed"),
            }
            // Digests recomputed: the proof does not check, or the record claims no certificate.
            if let Some(t) = resealed(&v) {
                let verdict = check_generator(&t);
                assert!(verdict.is_err(), "{path}, {name}: the re-sealed edit passed funnel check");
            }
            refused += 1;
        }
    }
    // Every fixture has at least the field edits; the shells and the Monte Carlo record add more.
    assert!(refused >= 4 * 30, "only {refused} edits applied");
}

#[test]
fn the_seal_names_the_field_that_was_edited() {
    let original = text(FIXTURES[0]);
    for (field, path) in [
        ("beta", vec!["beta"]),
        ("K", vec!["K", "0"]),
        ("certificate.shells", vec!["certificate", "shells", "0", "rate"]),
        ("certificate.gamma", vec!["certificate", "gamma"]),
    ] {
        let mut v: Value = serde_json::from_str(&original).unwrap();
        let x = at(&mut v, &path).unwrap();
        assert!(if field == "K" { scale_polynomial(x, 1.5) } else { scale(x, 1.5) }, "{field}");
        let e = FunnelGenerator::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
    }
    // Deleting a certified field is an edit like any other.
    let mut v: Value = serde_json::from_str(&original).unwrap();
    v["certificate"].as_object_mut().unwrap().remove("check");
    let e = FunnelGenerator::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("`certificate.check`"), "{e}");
    // Without a seal there is no certificate, and check names that.
    let mut v: Value = serde_json::from_str(&original).unwrap();
    v["certificate"].as_object_mut().unwrap().remove("digests");
    let g = FunnelGenerator::from_json(&v.to_string()).unwrap();
    assert!(!g.certificate.is_certified());
    assert_eq!(check_generator(&g).unwrap_err(), ProofFailure::Unsealed);
}

#[test]
fn a_halved_beta_with_fresh_digests_fails_the_decrease_condition() {
    // The case of the issue: β halved, the certificate left as it was (digests recomputed).
    let mut v: Value = serde_json::from_str(&text("tests/fixtures/pendulum_theta05.json")).unwrap();
    scale(&mut v["beta"], 0.5);
    let g = resealed(&v).unwrap();
    match check_generator(&g) {
        Err(ProofFailure::Condition { program, .. }) => assert_eq!(program, "decrease"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn funnel_check_passes_every_shipped_generator_and_refuses_a_tampered_one() {
    let mut files: Vec<String> = std::fs::read_dir("tests/fixtures")
        .unwrap()
        .chain(std::fs::read_dir("tests/fixtures/robots").unwrap())
        .map(|e| e.unwrap().path().display().to_string())
        // Generators only: the plan fixtures (`*_plan.json`) are plans.
        .filter(|p| p.ends_with(".json") && !p.contains("double_integrator_lqr") && !p.ends_with("_plan.json"))
        .collect();
    files.sort();
    let mut args = vec!["check", "--json"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, err) = funnel(&args);
    assert_eq!(code, 0, "{out}\n{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v.as_array().unwrap().len(), files.len());
    assert!(v.as_array().unwrap().iter().all(|r| r["passed"] == true), "{out}");

    // The hand-certified LQR fixture carries no proof: refused, with what to do.
    let (code, out, _) = funnel(&["check", "tests/fixtures/double_integrator_lqr.json"]);
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("funnel prove"), "{out}");

    // β halved by hand: exit 4, the field named, the file untouched.
    let bad = tmp_in("tampering", "beta.json");
    let mut v: Value = serde_json::from_str(&text("tests/fixtures/pendulum_theta05.json")).unwrap();
    scale(&mut v["beta"], 0.5);
    std::fs::write(&bad, v.to_string()).unwrap();
    let before = std::fs::read(&bad).unwrap();
    let (code, out, err) = funnel(&["check", bad.to_str().unwrap()]);
    assert_eq!(code, 4, "{out}\n{err}");
    assert!(out.contains("`beta`"), "{out}");
    assert_eq!(std::fs::read(&bad).unwrap(), before);
    // …and `show` and `plan` refuse it too, naming the field.
    let (code, _, err) = funnel(&["show", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("`beta`"), "{err}");
    let out_plan = tmp_in("tampering", "never.json");
    let (code, _, err) = funnel(&[
        "plan",
        "examples/scenes/pendulum_evasive.json",
        "-g",
        bad.to_str().unwrap(),
        "-o",
        out_plan.to_str().unwrap(),
    ]);
    assert!(!out_plan.exists());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`beta`"), "{err}");

    // `funnel prove` certifies a file as it is: the hand-edited β is proved or refused, and a
    // proved file passes `funnel check`.
    let proved = tmp_in("tampering", "proved.json");
    let (code, out, err) = funnel(&["prove", "tests/fixtures/pendulum_theta05.json", "-o", proved.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    let (code, out, _) = funnel(&["check", proved.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
}

#[test]
fn check_plan_refuses_a_plan_whose_generator_or_reference_was_tampered_with() {
    let dir = tmp_in("tampering", "plan.json");
    let (code, out, err) = funnel(&[
        "plan",
        "examples/scenes/reach_avoid.json",
        "-g",
        "tests/fixtures/bicycle.json",
        "--seed",
        "1",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let (code, out, err) = funnel(&["check-plan", dir.to_str().unwrap(), "--trials", "20", "--json"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let honest: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(honest["proofs_checked"], 1, "{out}");
    let drift = honest["reference_drift"].as_f64().unwrap();
    assert!(drift < funnel_rrt::check::REFERENCE_TOLERANCE, "{out}");

    let plan: Value = serde_json::from_str(&text(dir.to_str().unwrap())).unwrap();

    // A generator edited inside the plan, digests recomputed: check-plan names it first.
    let mut p = plan.clone();
    let mut g = FunnelGenerator::from_json(&p["generators"][0].to_string()).unwrap();
    g.k[0] = &g.k[0] * 1.03;
    g.seal();
    p["generators"][0] = serde_json::from_str(&g.to_json()).unwrap();
    let f = tmp_in("tampering", "plan_k.json");
    std::fs::write(&f, p.to_string()).unwrap();
    let (code, out, _) = funnel(&["check-plan", f.to_str().unwrap(), "--trials", "0", "--json"]);
    assert_eq!(code, 4, "{out}");
    let r: Value = serde_json::from_str(&out).unwrap();
    assert!(r["problems"][0].as_str().unwrap().contains("does not pass `funnel check`"), "{out}");

    // Edited by hand (no new digests): the plan file is refused when read.
    let mut p = plan.clone();
    scale(&mut p["generators"][0]["beta"], 0.5);
    let f = tmp_in("tampering", "plan_beta.json");
    std::fs::write(&f, p.to_string()).unwrap();
    let (code, _, err) = funnel(&["check-plan", f.to_str().unwrap(), "--trials", "0"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`beta`"), "{err}");

    // A reference that drifts: every stored state after the first moved by k·δ in x, so each
    // step is off by δ — below the tolerance at every step — but the sum is not.
    let mut p = plan.clone();
    let steps: usize = p["segments"].as_array().unwrap().iter().map(|s| s["inputs"].as_array().unwrap().len()).sum();
    let delta = 4.0 * funnel_rrt::check::REFERENCE_TOLERANCE / steps as f64;
    assert!(delta < funnel_rrt::check::REFERENCE_TOLERANCE);
    let mut k = 0usize;
    for seg in p["segments"].as_array_mut().unwrap() {
        let states = seg["states"].as_array_mut().unwrap();
        let n = states.len();
        for (j, s) in states.iter_mut().enumerate() {
            // The first state of a later segment is the last of the one before: same offset.
            let off = (k + j) as f64 * delta;
            let x = s[0].as_f64().unwrap();
            s[0] = serde_json::json!(x + off);
        }
        k += n - 1;
    }
    let f = tmp_in("tampering", "plan_drift.json");
    std::fs::write(&f, p.to_string()).unwrap();
    let (code, out, err) = funnel(&["check-plan", f.to_str().unwrap(), "--trials", "0", "--json"]);
    assert_eq!(code, 4, "{out}\n{err}");
    let r: Value = serde_json::from_str(&out).unwrap();
    assert!(r["reference_error"].as_f64().unwrap() < funnel_rrt::check::REFERENCE_TOLERANCE, "{out}");
    assert!(r["reference_drift"].as_f64().unwrap() > funnel_rrt::check::REFERENCE_TOLERANCE, "{out}");
    assert!(r["problems"].as_array().unwrap().iter().any(|m| m.as_str().unwrap().contains("add up to")), "{out}");
}
