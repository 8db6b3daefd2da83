//! `SynthesisSpec::builder`: a spec set up in Rust is the spec the same `[synthesis]` TOML
//! table gives — equal field by field, refused with the same messages, and synthesised to the
//! same generator.
//!
//! Run: `cargo test --release -p funnel-synth --test builder`

use funnel_core::System;
use funnel_synth::{synthesize, SynthError, SynthesisOptions, SynthesisSpec};

fn examples(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// `ẋ = u + d`, `|u| ≤ 1`, `|d| ≤ 0.3`, reference `ẋ_r = u_r`, with its `[synthesis]` table.
const SCALAR: &str = include_str!("../../../tests/fixtures/scalar.toml");

/// The scalar system without its `[synthesis]` table (the table is the file's last section).
fn scalar_without_synthesis() -> System {
    let (head, _) = SCALAR.split_once("\n[synthesis]\n").expect("the fixture has a [synthesis] table");
    System::from_toml_str(head).unwrap()
}

#[test]
fn the_builder_reproduces_the_pendulum_spec() {
    let system = System::load(&examples("pendulum.toml")).unwrap();
    let toml = SynthesisSpec::from_system(&system).unwrap();
    let mut b = SynthesisSpec::builder(&system);
    b.tracking("theta", -0.2, 0.2)
        .tracking("omega", -0.2, 0.2)
        .nominal("theta_r", 0.0)
        .nominal("omega_r", 0.0)
        .nominal("u_r", 0.0)
        .region_max("theta_r", -0.5, 0.5)
        .region_max("omega_r", -1.0, 1.0)
        .region_max("u_r", -1.0, 1.0)
        .region_expand("theta_r", -10.0, 10.0)
        .region_expand("omega_r", -10.0, 10.0)
        .region_expand("u_r", -1.0, 1.0)
        .degree_v(2)
        .degree_k(2)
        .degree_input_multiplier(0);
    // An unset horizon is the infinite one.
    assert_eq!(b.build().unwrap(), toml);
    let built = b.horizon(f64::INFINITY).build().unwrap();
    assert_eq!(built, toml);
    // The keys left unset are unset in both (chosen later from the system).
    assert!(built.unset.taylor_degree && built.unset.lump_scale && !built.unset.degree_input_multiplier);
    // Not a vacuous comparison: one key changed changes the spec.
    let mut other = b.clone();
    other.degree_k(3);
    assert_ne!(other.build().unwrap(), toml);
}

/// Time-varying: a horizon, bounds and a nominal reference polynomial in `t`, lump_scale.
#[test]
fn the_builder_reproduces_the_time_varying_stopping_spec() {
    let system = System::load(&examples("bicycle_stopping.toml")).unwrap();
    let toml = SynthesisSpec::from_system(&system).unwrap();
    let built = SynthesisSpec::builder(&system)
        .tracking("e_along", -0.3, 0.3)
        .tracking("e_cross", -0.3, 0.3)
        .tracking("e_theta", -0.3, 0.3)
        .tracking("e_v", -0.3, 0.3)
        .horizon(1.0)
        .nominal("v_r", "1.5*(1 - t)")
        .nominal("u_r1", -1.5)
        .nominal("u_r2", 0.0)
        .region_max("v_r", "1.0*(1 - t)", "2.0*(1 - t)")
        .region_max("u_r1", -2.0, -1.0)
        .region_max("u_r2", "-0.5*(1 - t)", "0.5*(1 - t)")
        .degree_v(2)
        .degree_k(2)
        .taylor_degree(2)
        .feedforward(true)
        .degree_input_multiplier(0)
        .lump_scale("v")
        .build()
        .unwrap();
    assert_eq!(built, toml);
    assert_eq!(built.horizon, Some(1.0));
    assert!(!built.nominal_t[3].is_constant(), "v_r's nominal is 1.5(1 − t)");
    assert_eq!(built.lump_scale, Some(("v_r".to_string(), "e_v".to_string())));
}

/// The table a builder holds is a `[synthesis]` table: written as TOML and read back, it gives
/// the same spec.
#[test]
fn the_builders_table_round_trips_through_toml_text() {
    let system = System::load(&examples("bicycle_stopping.toml")).unwrap();
    let mut b = SynthesisSpec::builder(&system);
    b.tracking("e_v", -0.3, 0.3)
        .horizon(1.0)
        .nominal("v_r", "1.5*(1 - t)")
        .region_max("v_r", "1.0*(1 - t)", "2.0*(1 - t)")
        .region_max("u_r1", -2.0, -1.0)
        .region_max("u_r2", -0.5, 0.5)
        .shape_search(0)
        .max_condition(500.0);
    let text = toml::to_string(b.table()).unwrap();
    let read: toml::Table = toml::from_str(&text).unwrap();
    assert_eq!(SynthesisSpec::from_table(&system, &read).unwrap(), b.build().unwrap(), "{text}");
}

/// The error of a builder and of the TOML table with the same mistake: the same
/// `SynthError::Spec`, naming the key.
fn assert_same_error(b: &funnel_synth::SynthesisSpecBuilder, toml_lines: &str, key: &str, words: &[&str]) {
    let e = b.build().unwrap_err();
    let SynthError::Spec(msg) = &e else { panic!("not a spec error: {e:?}") };
    println!("{msg}");
    assert!(msg.starts_with(&format!("[synthesis].{key}: ")), "the key `{key}` is not named first: {msg}");
    for w in words {
        assert!(msg.contains(w), "`{w}` is missing from: {msg}");
    }
    let system = scalar_without_synthesis();
    let table: toml::Table = toml::from_str(toml_lines).unwrap();
    let from_toml = SynthesisSpec::from_table(&system, &table).unwrap_err();
    assert_eq!(msg, &from_toml.to_string(), "the builder's message differs from the TOML path's");
}

#[test]
fn bad_values_are_refused_naming_the_key() {
    let system = scalar_without_synthesis();
    // A valid base, so that each case has exactly one mistake.
    let base = || {
        let mut b = SynthesisSpec::builder(&system);
        b.tracking("x", -0.2, 0.2)
            .region_max("x_r", -5.0, 5.0)
            .region_max("u_r", -1.0, 1.0)
            .region_expand("u_r", -1.0, 1.0);
        b
    };
    let base_toml = "tracking = { x = [-0.2, 0.2] }\nregion_max = { x_r = [-5, 5], u_r = [-1, 1] }\n\
                     region_expand = { u_r = [-1, 1] }\n";
    base().build().unwrap();

    let mut b = base();
    b.degree_v(3);
    assert_same_error(&b, &format!("{base_toml}degree_v = 3"), "degree_v", &["even in the errors"]);
    let mut b = base();
    b.degree_v(5);
    assert_same_error(&b, &format!("{base_toml}degree_v = 5"), "degree_v", &["5 must be in 2..=4"]);

    let mut b = base();
    b.tracking("y", -0.1, 0.1);
    let toml = base_toml.replace("x = [-0.2, 0.2]", "x = [-0.2, 0.2], y = [-0.1, 0.1]");
    assert_same_error(&b, &toml, "tracking.y", &["`y` is not an error variable", "e_x"]);

    let mut b = base();
    b.horizon(-1.0);
    assert_same_error(&b, &format!("{base_toml}horizon = -1.0"), "horizon", &["-1", "\"infinite\""]);

    // The same error given by its state's and its error's name.
    let mut b = base();
    b.tracking("e_x", -0.1, 0.1);
    let toml = base_toml.replace("x = [-0.2, 0.2]", "x = [-0.2, 0.2], e_x = [-0.1, 0.1]");
    assert_same_error(&b, &toml, "tracking.x", &["given twice"]);

    let mut b = base();
    b.degree_k(0);
    assert_same_error(&b, &format!("{base_toml}degree_k = 0"), "degree_k", &["0 must be in 1..=5"]);

    let mut b = base();
    b.degree_multiplier(3);
    assert_same_error(&b, &format!("{base_toml}degree_multiplier = 3"), "degree_multiplier", &["even degree"]);

    let mut b = base();
    b.region_expand("x_r", 1.0, 2.0);
    let toml =
        base_toml.replace("region_expand = { u_r = [-1, 1] }", "region_expand = { u_r = [-1, 1], x_r = [1, 2] }");
    assert_same_error(&b, &toml, "region_expand.x_r", &["must contain 0"]);

    let mut b = base();
    b.nominal("x_r", 7.0);
    assert_same_error(&b, &format!("{base_toml}nominal = {{ x_r = 7 }}"), "nominal.x_r", &["outside region_max"]);

    let mut b = base();
    b.nominal("x_r", "1 - t");
    assert_same_error(
        &b,
        &format!("{base_toml}nominal = {{ x_r = \"1 - t\" }}"),
        "nominal.x_r",
        &["need a finite horizon"],
    );

    let mut b = base();
    b.lump_scale("y");
    assert_same_error(&b, &format!("{base_toml}lump_scale = \"y\""), "lump_scale", &["`y` is not a state"]);

    let mut b = base();
    b.max_condition(0.5);
    assert_same_error(&b, &format!("{base_toml}max_condition = 0.5"), "max_condition", &["at least 1"]);

    // Values no TOML file can hold are refused too, never a panic.
    let mut b = base();
    b.p_max(f64::NAN);
    let e = b.build().unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].p_max: NaN is not finite"), "{e}");
    let mut b = base();
    b.horizon(f64::NEG_INFINITY);
    let e = b.build().unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].horizon: -inf is not finite"), "{e}");
    let mut b = base();
    b.tracking("x", f64::NEG_INFINITY, 0.2);
    let e = b.build().unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].tracking.x: -inf is not finite"), "{e}");
    let mut b = base();
    b.region_max("u_r", "", "1 +");
    let e = b.build().unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].region_max.u_r: "), "{e}");
}

/// The scalar fixture's `[synthesis]` table, built on the system without it, synthesises to
/// the generator the TOML path synthesises.
#[test]
fn a_synthesis_from_a_built_spec_certifies_the_same_generator() {
    let full = System::from_toml_str(SCALAR).unwrap();
    let toml_spec = SynthesisSpec::from_system(&full).unwrap();

    let bare = scalar_without_synthesis();
    let e = SynthesisSpec::from_system(&bare).unwrap_err();
    assert!(matches!(e, SynthError::Spec(_)) && e.to_string().contains("no [synthesis] table"), "{e}");
    let built = SynthesisSpec::builder(&bare)
        .tracking("x", -0.2, 0.2)
        .region_max("x_r", -5.0, 5.0)
        .region_max("u_r", -1.0, 1.0)
        .region_expand("u_r", -1.0, 1.0)
        .degree_k(1)
        .build()
        .unwrap();
    assert_eq!(built, toml_spec);

    let options = SynthesisOptions::default();
    let from_toml = synthesize(&full, &toml_spec, &options, &mut |_| {}).unwrap();
    let from_builder = synthesize(&bare, &built, &options, &mut |ev| println!("{ev}")).unwrap();
    let (a, b) = (from_toml.generator.as_ref().unwrap(), from_builder.generator.as_ref().unwrap());
    assert!(b.certificate.is_certified());
    assert_eq!(from_builder.bracket(), from_toml.bracket());
    assert!(from_builder.p_certified.unwrap() > 0.6, "the analytic bound is 0.7: {:?}", from_builder.bracket());
    assert_eq!(b.v, a.v, "V̂");
    assert_eq!(b.k, a.k, "K̂");
    assert_eq!(b.region, a.region, "region");
    assert_eq!(b.tracking_bounds, a.tracking_bounds);
    // The same certificate, proof included; the digests differ only as the embedded spec texts do.
    let unsealed = |c: &funnel_core::Certificate| funnel_core::Certificate { digests: Default::default(), ..c.clone() };
    assert_eq!(unsealed(&b.certificate), unsealed(&a.certificate));
}
