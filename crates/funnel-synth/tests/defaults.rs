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

/// Loads one of the example robots (examples/robots/NAME.toml).
fn robot(name: &str) -> (System, SynthesisSpec) {
    load(&format!("robots/{name}.toml"))
}

#[test]
fn a_quadrotor_is_an_lmi_design_split_per_axis() {
    let (system, spec) = robot("quadrotor");
    let (chosen, why) = resolve(&system, &spec).unwrap();
    // Affine error dynamics: linear K̂ and constant multipliers, every condition a quadratic form.
    let keys = (chosen.degree_k, chosen.degree_lambda, chosen.degree_multiplier, chosen.degree_input_multiplier);
    assert_eq!(keys, (1, 0, 0, 0), "{why:?}");
    assert!(why.len() == 1 && why[0].contains("affine"), "{why:?}");
    // One sign flip per axis: (e_p, e_v, a_r, w) of x, of y, of z, each with its own input.
    let f = Formulation::new(&system, &chosen).unwrap();
    let s = f.symmetry.as_ref().expect("the axes are symmetries");
    assert_eq!(s.generators.len(), 3, "{}", s.describe());
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let g = s.generators.iter().find(|g| g.flipped.contains(&format!("e_p{axis}"))).expect("an axis flip");
        let mut want = vec![format!("e_p{axis}"), format!("e_v{axis}"), format!("a{axis}_r"), format!("w{axis}")];
        want.sort();
        let mut got = g.flipped.clone();
        got.sort();
        assert_eq!(got, want);
        assert_eq!(g.input_odd, (0..3).map(|j| j == k).collect::<Vec<_>>());
    }
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    let g = r.generator.as_ref().expect("certified");
    assert!(g.certificate.is_certified());
    assert_eq!(g.certificate.check, Some(funnel_core::generator::SosCheckLevel::Rigorous));
    // The whole of region_max, in two SDPs whose Gram blocks are at most 1 + 3 + 3 + 3: the
    // decrease condition's basis (1, e, w) split per axis (before: one block of order 55).
    assert_eq!(r.p_certified, Some(spec.p_max), "{:?}", r.bracket());
    let largest = r.sdps.iter().flat_map(|s| s.sizes.psd_orders.iter().copied()).max().unwrap();
    assert!(largest <= 10, "largest Gram block {largest}");
    // V̂ has no term coupling two axes; K̂ of each axis reads only its own errors.
    let axis = |v: &str| {
        let name = v.trim_end_matches("_r");
        ["x", "y", "z"].iter().position(|a| name.ends_with(a)).unwrap_or_else(|| panic!("`{v}`: no axis"))
    };
    let coupled = |p: &funnel_core::Polynomial| {
        p.terms().any(|(m, c)| {
            let used: Vec<usize> =
                m.exponents().iter().zip(p.vars()).filter(|(a, _)| **a > 0).map(|(_, v)| axis(v)).collect();
            c.abs() > 0.0 && used.windows(2).any(|w| w[0] != w[1])
        })
    };
    assert!(!coupled(&g.v), "V̂ = {}", g.v);
    for (j, k) in g.k.iter().enumerate() {
        assert!(!coupled(k), "K̂_{j} = {k}");
    }
}

#[test]
fn a_dubins_airplane_gets_a_quadratic_feedback_on_its_quadratic_model() {
    let (system, spec) = robot("airplane");
    let (chosen, why) = resolve(&system, &spec).unwrap();
    // Degree 3 Taylor models are too large; on degree 2 models K̂ stays quadratic.
    assert_eq!((chosen.taylor_degree, chosen.degree_k, chosen.degree_input_multiplier), (2, 2, 0), "{why:?}");
    assert!(why.iter().any(|w| w.starts_with("degree_k = 2: the dynamics' Taylor models")), "{why:?}");
    // The plane's mirror and the height are two symmetries.
    let f = Formulation::new(&system, &chosen).unwrap();
    let s = f.symmetry.as_ref().expect("symmetric");
    assert_eq!(s.generators.len(), 2, "{}", s.describe());
    assert!(s
        .generators
        .iter()
        .any(|g| g.flipped.iter().any(|v| v == "e_pz") && !g.flipped.iter().any(|v| v == "e_cross")));
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    let g = r.generator.as_ref().expect("certified");
    assert!(g.certificate.is_certified());
    assert_eq!(r.p_certified, Some(spec.p_max), "{:?}", r.bracket());
}
