//! Mistakes in a spec are reported in the spec's terms — the key, the value, what is allowed —
//! before any SOS program is built, never as a solver or LQR failure: degenerate bounds, a
//! tracking bound given twice, names that clash with the remainder variables, typo'd keys,
//! SDPs past the size limits. And the bisection stops after a bounded number of halvings.
//!
//! Run: `cargo test -p funnel-synth --test spec_errors --release`

use funnel_core::System;
use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};
use std::time::Instant;

/// `ẋ = u + d`, `|u| ≤ 1`, `|d| ≤ 0.3`, reference `ẋ_r = u_r`: the scalar system of the
/// synthesis tests, certifiable in a fraction of a second.
const SCALAR: &str = include_str!("../../../tests/fixtures/scalar.toml");

/// The scalar spec with `from` replaced by `to` (which must occur).
fn scalar_with(from: &str, to: &str) -> String {
    assert!(SCALAR.contains(from), "`{from}` is not in the spec");
    SCALAR.replacen(from, to, 1)
}

/// The error of reading the spec and its `[synthesis]` table (or of the synthesis itself when
/// both read), as text.
fn error_of(text: &str) -> String {
    let system = match System::from_toml_str(text) {
        Ok(s) => s,
        Err(e) => return e.to_string(),
    };
    let spec = match SynthesisSpec::from_system(&system) {
        Ok(s) => s,
        Err(e) => return e.to_string(),
    };
    match synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}) {
        Ok(r) => panic!("expected an error, got a synthesis with bracket {:?}", r.bracket()),
        Err(e) => e.to_string(),
    }
}

fn assert_names(text: &str, words: &[&str]) {
    let e = error_of(text);
    println!("{e}");
    for w in words {
        assert!(e.contains(w), "`{w}` is missing from: {e}");
    }
    for never in ["LQR", "infeasible", "numerical trouble", "solver"] {
        assert!(!e.contains(never), "a spec mistake reported as a solver failure (`{never}`): {e}");
    }
}

#[test]
fn degenerate_bounds_name_the_key_and_the_reason() {
    let tracking = "tracking = { x = [-0.2, 0.2] }";
    let region = "region_max = { x_r = [-5, 5], u_r = [-1, 1] }";
    for (from, to, words) in [
        // lo = hi: an empty funnel.
        (tracking, "tracking = { x = [0.1, 0.1] }", &["[synthesis].tracking.x", "must contain 0", "[0.1, 0.1]"][..]),
        (tracking, "tracking = { x = [0, 0] }", &["[synthesis].tracking.x", "must contain 0"][..]),
        // A radius the scaling cannot take (it was an LQR failure before).
        (tracking, "tracking = { x = [-1e-300, 1e-300] }", &["[synthesis].tracking.x", "radius", "1e-300"][..]),
        (tracking, "tracking = { x = [-1e308, 1e308] }", &["[synthesis].tracking.x", "1e308", "beyond ±1e6"][..]),
        (region, "region_max = { x_r = [-1e308, 1e308], u_r = [-1, 1] }", &["region_max.x_r", "1e308", "beyond"][..]),
        (region, "region_max = { x_r = [-5, 5], u_r = [0, 1e-300] }", &["region_max.u_r", "width 1e-300"][..]),
        (
            "region_expand = { u_r = [-1, 1] }",
            "region_expand = { u_r = [-1e-300, 0] }",
            &["region_expand.u_r", "width 1e-300", "smallest allowed 1e-6"][..],
        ),
        ("degree_k = 1", "degree_k = 1\nnominal = { x_r = 1e300 }", &["nominal.x_r", "1e300"][..]),
        ("u = [-1, 1]", "u = [1, 1]", &["[system.bounds].u", "width 0", "room to act"][..]),
        ("u = [-1, 1]", "u = [-1e308, 1e308]", &["[system.bounds].u", "1e308"][..]),
        ("d = [-0.3, 0.3]", "d = [-1e-300, 1e-300]", &["[system.bounds].d", "width 2e-300"][..]),
        ("degree_k = 1", "degree_k = 1\np_max = 1e300", &["[synthesis].p_max", "1e300", "[1e-6, 1e6]"][..]),
        ("degree_k = 1", "degree_k = 1\nhorizon = 1e-300", &["[synthesis].horizon", "1e-300"][..]),
        ("degree_k = 1", "degree_k = 1\nmax_condition = 1e300", &["[synthesis].max_condition", "1e300"][..]),
        (
            region,
            "horizon = 1.0\nregion_max = { x_r = [\"-1e300*t\", \"5\"], u_r = [-1, 1] }",
            &["region_max.x_r", "coefficient", "1e300"][..],
        ),
    ] {
        assert_names(&scalar_with(from, to), words);
    }
}

#[test]
fn pinned_values_are_still_allowed() {
    // lo = hi pins a reference variable or makes a disturbance a constant: not degenerate.
    for (from, to) in [
        ("region_max = { x_r = [-5, 5], u_r = [-1, 1] }", "region_max = { x_r = [-5, 5], u_r = [0, 0] }"),
        ("d = [-0.3, 0.3]", "d = [0.1, 0.1]"),
    ] {
        let system = System::from_toml_str(&scalar_with(from, to)).unwrap();
        SynthesisSpec::from_system(&system).unwrap();
    }
}

#[test]
fn a_tracking_bound_given_twice_is_refused() {
    let e =
        error_of(&scalar_with("tracking = { x = [-0.2, 0.2] }", "tracking = { x = [-0.2, 0.2], e_x = [-0.1, 0.1] }"));
    assert!(e.contains("[synthesis].tracking.") && e.contains("given twice") && e.contains("`e_x`"), "{e}");
    // On the pendulum, by state and by error name.
    let text = include_str!("../../../examples/pendulum.toml")
        .replace("tracking = { theta = [-0.2, 0.2],", "tracking = { theta = [-0.2, 0.2], e_theta = [-0.3, 0.3],");
    assert_names(&text, &["tracking.", "`e_theta`", "given twice", "`theta`"]);
}

#[test]
fn names_that_clash_with_remainder_variables_are_refused() {
    // The pendulum's sin(θ) gets the Taylor remainder w_0: a reference state named so would
    // be confused with it (it used to surface as a duplicate variable in the error dynamics).
    let text = include_str!("../../../examples/pendulum.toml").replace("theta_r", "w_0");
    assert_names(&text, &["[reference].states", "`w_0`", "reserved", "Taylor remainders"]);
    let text = SCALAR.replace("\"d\"", "\"dw_e_x\"").replace("d = [", "dw_e_x = [").replace("u + d", "u + dw_e_x");
    assert_names(&text, &["[system].disturbances", "`dw_e_x`", "lumped remainders"]);
}

#[test]
fn typos_get_the_closest_key_suggested() {
    assert_names(&scalar_with("degree_k = 1", "degre_k = 1"), &["[synthesis].degre_k", "did you mean `degree_k`?"]);
    assert_names(
        &scalar_with("degree_k = 1", "degree_k = 1\nbisection_tolerance = 0.01"),
        &["bisection_tolerance", "did you mean `bisection_tol`?", "known keys"],
    );
    assert_names(
        &scalar_with("degree_k = 1", "degree_k = 1\nmax_gram_ordr = 10"),
        &["max_gram_ordr", "did you mean `max_gram_order`?"],
    );
    assert_names(
        &scalar_with("tracking = { x = [-0.2, 0.2] }", "tracking = { e_y = [-0.2, 0.2] }"),
        &["tracking.e_y", "not an error variable", "did you mean `e_x`?"],
    );
    assert_names(
        &scalar_with("region_expand = { u_r = [-1, 1] }", "region_expand = { ur = [-1, 1] }"),
        &["region_expand.ur", "not a reference variable", "did you mean `u_r`?"],
    );
}

/// A chain of `n` integrators with a degree-5 controller: its SDPs are far past the default
/// limits, and the refusal comes before anything is built.
fn chain(n: usize, extra: &str) -> String {
    let states: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let refs: Vec<String> = states.iter().map(|s| format!("{s}_r")).collect();
    let quote = |v: &[String]| v.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", ");
    let dyn_of = |names: &[String], input: &str| {
        (0..n)
            .map(|i| format!("{} = \"{}\"", names[i], if i + 1 < n { &names[i + 1] } else { input }))
            .collect::<Vec<_>>()
    };
    format!(
        "[system]\nname = \"chain\"\nstates = [{}]\ninputs = [\"u\"]\nerror = \"difference\"\n[system.dynamics]\n{}\n\
         [system.bounds]\nu = [-1, 1]\n[reference]\nstates = [{}]\ninputs = [\"u_r\"]\n[reference.dynamics]\n{}\n\
         [synthesis]\ntracking = {{ x0 = [-0.2, 0.2] }}\nregion_max = {{ u_r = [-0.5, 0.5] }}\ndegree_k = 5\n\
         degree_multiplier = 4\ndegree_lambda = 4\n{extra}\n",
        quote(&states),
        dyn_of(&states, "u").join("\n"),
        quote(&refs),
        dyn_of(&refs, "u_r").join("\n"),
    )
}

#[test]
fn sdps_past_the_size_limits_are_refused_before_they_are_built() {
    let t0 = Instant::now();
    let e = error_of(&chain(12, ""));
    println!("{e} ({:.2} s)", t0.elapsed().as_secs_f64());
    for w in ["[synthesis].max_gram_order", "order up to", "max_gram_order = 150", "raise max_gram_order"] {
        assert!(e.contains(w), "`{w}` missing: {e}");
    }
    assert!(t0.elapsed().as_secs_f64() < 30.0, "the refusal must come before the programs are built");
    // Each limit is named by its own option.
    for (limit, key) in [
        ("max_sdp_columns = 10", "max_sdp_columns"),
        ("max_sdp_columns = 4000000000\nmax_sdp_memory_mb = 1", "max_sdp_memory_mb"),
    ] {
        let e = error_of(&chain(12, &format!("max_gram_order = 100000\n{limit}")));
        let limit = limit.rsplit('\n').next().unwrap();
        assert!(e.contains(&format!("[synthesis].{key}")) && e.contains(limit), "{e}");
    }
    // The scalar spec fits the defaults, and a tiny limit refuses even it.
    assert_names(
        &scalar_with("degree_k = 1", "degree_k = 1\nmax_gram_order = 3"),
        &["max_gram_order = 3", "order up to"],
    );
}

#[test]
fn the_bisection_stops_after_its_cap_whatever_the_tolerance() {
    let system = System::from_toml_str(&scalar_with("degree_k = 1", "degree_k = 1\nbisection_tol = 1e-300")).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    assert!(r.bisection_capped);
    let cap = funnel_synth::bisection::MAX_BISECTION_STEPS;
    assert_eq!(r.attempts.len(), cap + 1, "p_max, then {cap} halvings");
    // The result is still a certified generator at the best p found.
    assert!(r.generator.is_some() && r.p_certified.unwrap() > 0.69);
    // A reachable tolerance is not capped.
    let system = System::from_toml_str(SCALAR).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    assert!(!r.bisection_capped && r.attempts.len() < 12);
}
