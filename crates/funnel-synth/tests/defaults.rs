//! Defaults that certify (`funnel_synth::defaults`): the tuning keys a `[synthesis]`
//! table leaves out are chosen from the system, each with its reason, and a key the table gives
//! is never changed. The paper's vehicle task written without the tuning keys
//! (examples/bicycle_plain.toml) certifies, and so does a rover the defaults were never tuned on
//! (examples/rover.toml: another wheelbase, other names, a speed state `s`).
//!
//! Run: `cargo test -p funnel-synth --test defaults --release -- --nocapture`

use funnel_core::System;
use funnel_synth::defaults::resolve;
use funnel_synth::{synthesize, Formulation, SynthesisOptions, SynthesisSpec};

fn load(name: &str) -> (System, SynthesisSpec) {
    let system = System::load(format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR")).as_ref()).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    (system, spec)
}

#[test]
fn left_out_keys_are_chosen_with_reasons_and_given_keys_are_kept() {
    let (system, spec) = load("bicycle_plain.toml");
    let (chosen, why) = resolve(&system, &spec).unwrap();
    // Degree 3 Taylor models make the vehicle's SDPs too large; 2 is the highest that fits.
    assert_eq!((chosen.taylor_degree, chosen.degree_input_multiplier), (2, 0), "{why:?}");
    assert!(why.iter().any(|w| w.starts_with("taylor_degree = 2") && w.contains("max_gram_order")), "{why:?}");
    assert!(why.iter().any(|w| w.starts_with("degree_input_multiplier = 0")), "{why:?}");
    assert!(!chosen.feedforward, "feed-forward is never chosen");
    // The formulation lumps the trig remainders and slide terms of ė_along, ė_cross by v.
    let f = Formulation::new(&system, &chosen).unwrap();
    assert!(f.choices.iter().any(|c| c.starts_with("lump_scale = \"v\"")), "{:?}", f.choices);
    assert!(f.lumped.iter().all(|(_, _, what)| what.contains("/ (v_r + e_v)")), "{:?}", f.lumped);

    // The tuned example gives every key: nothing is chosen, the spec is unchanged.
    let (system, spec) = load("bicycle.toml");
    let (same, why) = resolve(&system, &spec).unwrap();
    assert!(why.is_empty() && same == spec, "{why:?}");
    assert!(Formulation::new(&system, &same).unwrap().choices.is_empty());
    // `lump_scale = "none"` turns lumping by a state off.
    let text = std::fs::read_to_string(format!("{}/../../examples/bicycle_plain.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
        .replace("degree_k = 2", "degree_k = 2\nlump_scale = \"none\"\ntaylor_degree = 2");
    let system = System::from_toml_str(&text).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let (spec, _) = resolve(&system, &spec).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    assert!(f.choices.is_empty() && f.lumped.iter().all(|(_, _, w)| !w.contains("v_r + e_v")), "{:?}", f.lumped);

    // The pendulum: its SDPs fit at degree 3, nothing to lump by, its input multiplier given.
    let (system, spec) = load("pendulum.toml");
    let (same, why) = resolve(&system, &spec).unwrap();
    assert!(why.is_empty() && same.taylor_degree == 3, "{why:?}");
}

/// Synthesises `name` without tuning keys and returns the certified half-width of `input`.
fn certified_width(name: &str, input: &str) -> f64 {
    let (system, spec) = load(name);
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    println!(
        "{name}: chosen {:?}; bracket {:?}, {} SDPs, {:.1} s",
        r.choices,
        r.bracket(),
        r.sdps.len(),
        r.total_time.as_secs_f64()
    );
    assert!(r.choices.iter().any(|c| c.starts_with("lump_scale")), "{:?}", r.choices);
    let g = r.generator.expect("certified");
    assert!(g.certificate.is_certified());
    assert_eq!(g.certificate.check, Some(funnel_core::generator::SosCheckLevel::Rigorous));
    let i = g.region.bounds().iter().position(|b| b.name == input).unwrap();
    let (lo, hi) = g.region.bounds_at(i, 0.0);
    (-lo).min(hi)
}

#[test]
fn the_paper_vehicle_task_without_tuning_keys_certifies() {
    // The paper certifies u_r2 ∈ [−0.6, 0.6].
    let w = certified_width("bicycle_plain.toml", "u_r2");
    assert!(w >= 0.6, "u_r2 ≤ {w}");
}

#[test]
fn an_unseen_rover_certifies_without_tuning_keys() {
    let w = certified_width("rover.toml", "steer_r");
    assert!(w >= 0.6, "steer_r ≤ {w}");
}

/// `ẋ = x⁵ + u`: the closed loop has degree 5, so `−V̂̇` has a leading part of degree 6 and of
/// no sign, which only `λ(V̂ − 1)` with `deg λ = 4` can cancel.
const QUINTIC: &str = r#"
[system]
name = "quintic"
states = ["x"]
inputs = ["u"]
disturbances = []
error = "difference"
[system.dynamics]
x = "x^5 + u"
[system.bounds]
u = [-1, 1]
[reference]
states = ["x_r"]
inputs = ["u_r"]
[reference.dynamics]
x_r = "u_r"
[synthesis]
tracking = { x = [-0.2, 0.2] }
region_max = { x_r = [-1, 1], u_r = [-1, 1] }
region_expand = { x_r = [-1, 1], u_r = [-1, 1] }
degree_k = 1
"#;

#[test]
fn the_free_multiplier_rises_to_the_degree_of_the_dynamics() {
    let system = System::from_toml_str(QUINTIC).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let (chosen, why) = resolve(&system, &spec).unwrap();
    assert_eq!(chosen.degree_lambda, 4, "{why:?}");
    assert!(why.iter().any(|w| w.starts_with("degree_lambda = 4") && w.contains("degree 5")), "{why:?}");
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    println!("quintic: chosen {:?}; bracket {:?}, {} SDPs", r.choices, r.bracket(), r.sdps.len());
    assert_eq!(r.why_uncertified(), None);
    let g = r.generator.as_ref().expect("certified with the chosen degree_lambda");
    assert!(g.certificate.is_certified() && r.p_certified.unwrap() > 0.1, "{:?}", r.bracket());

    // Given, the key is kept: with deg λ = 2 no p certifies, and the result says why.
    let text = QUINTIC.replace("degree_k = 1", "degree_k = 1\ndegree_lambda = 2");
    let system = System::from_toml_str(&text).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let (kept, why) = resolve(&system, &spec).unwrap();
    assert!(kept.degree_lambda == 2 && why.iter().all(|w| !w.starts_with("degree_lambda")), "{why:?}");
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    assert!(r.generator.is_none(), "{:?}", r.bracket());
    let reason = r.why_uncertified().expect("a reason");
    println!("quintic with degree_lambda = 2: {reason}");
    assert!(reason.contains("infeasible"), "{reason}");
}
