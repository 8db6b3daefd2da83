//! `V̂ = eᵀP(x_r)e` (`degree_v_ref`): the formulation brings the reference's rate into `V̂̇`,
//! the tracking containment is proved on the whole reference box (not at its ends), and a
//! synthesis with it certifies a funnel the closed loop respects.
//!
//! Run: `cargo test --release -p funnel-synth --test reference_dependent`

use funnel_core::{Polynomial, System};
use funnel_synth::containment::{quadratic_margins, quadratic_proved};
use funnel_synth::problem::Formulation;
use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};

fn examples(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

const DRIFT: &str = include_str!("../../../tests/fixtures/quadratic_drift.toml");

fn with_key(text: &str, line: &str) -> System {
    System::from_toml_str(&format!("{text}\n{line}\n")).unwrap()
}

/// The pendulum of `examples/pendulum.toml` with `degree_v_ref = 2`.
fn pendulum() -> (System, SynthesisSpec, Formulation) {
    let text = std::fs::read_to_string(examples("pendulum.toml")).unwrap();
    let system = with_key(&text, "degree_v_ref = 2");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    (system, spec, f)
}

/// `V̂ = (a + bθ_r²)(e_θ² + e_ω²)` over the formulation's variables.
fn isotropic(f: &Formulation, a: f64, b: f64) -> Polynomial {
    assert_eq!(f.vvars.len(), 3, "{:?}", f.vvars);
    Polynomial::from_terms(
        f.vvars.clone(),
        vec![(vec![2, 0, 0], a), (vec![0, 2, 0], a), (vec![2, 0, 2], b), (vec![0, 2, 2], b)],
    )
    .unwrap()
}

#[test]
fn the_pendulum_v_depends_on_theta_r_and_its_rate_enters_the_decrease() {
    let (_, _, f) = pendulum();
    assert_eq!(f.vref_vars, ["theta_r"]);
    // θ̇_r = ω_r: ω_r occurs in no error equation, but in ∂V̂/∂θ_r · θ̇_r.
    assert_eq!(f.rate_vars, ["omega_r"]);
    assert!(f.mvars.iter().any(|v| v == "omega_r") && !f.kvars.iter().any(|v| v == "omega_r"));
    // The sign symmetry (e, θ_r, u_r) ↦ −(e, θ_r, u_r) extends to ω_r, so 2θ_r ω_r eᵀP₂e is invariant.
    let s = f.symmetry.as_ref().expect("the pendulum is symmetric");
    assert_eq!(s.generators.len(), 1, "{s:?}");
    let flipped = &s.generators[0].flipped;
    assert!(flipped.iter().any(|v| v == "theta_r") && flipped.iter().any(|v| v == "omega_r"));
}

#[test]
fn v_ref_states_name_what_v_depends_on_and_those_k_lacks_join_both_conditions_with_their_boxes() {
    let text = std::fs::read_to_string(examples("pendulum.toml")).unwrap();
    let system = with_key(&text, "degree_v_ref = 2\nv_ref_states = [\"theta_r\", \"omega_r\"]");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    assert_eq!(f.vref_vars, ["theta_r", "omega_r"]);
    // ω_r is V̂'s own variable now, and K̂ still lacks it: it joins the decrease condition and,
    // since σ(1 − V̂) carries it, the input-limit conditions, each with its region box.
    assert_eq!(f.rate_vars, ["omega_r"]);
    assert!(f.vvars.iter().any(|v| v == "omega_r") && !f.kvars.iter().any(|v| v == "omega_r"));
    assert!(f.mvars.iter().any(|v| v == "omega_r") && f.ivars.iter().any(|v| v == "omega_r"));
    // θ̇_r = ω_r and ω̇_r = u_r are equivariant when ω_r flips with θ_r and u_r.
    let s = f.symmetry.as_ref().expect("the pendulum is symmetric");
    assert!(s.flips("omega_r"));

    // Errors name the key and the problem.
    for (line, needle) in [
        ("v_ref_states = [\"theta_r\"]", "needs degree_v_ref > 0"),
        ("degree_v_ref = 2\nv_ref_states = [\"u_r\"]", "`u_r` is not a reference state"),
        ("degree_v_ref = 2\nv_ref_states = [\"theta_r\", \"theta_r\"]", "named twice"),
        ("degree_v_ref = 2\nv_ref_states = []", "is empty"),
        ("degree_v_ref = 2\nv_ref_states = \"theta_r\"", "not a list"),
    ] {
        let e = SynthesisSpec::from_system(&with_key(&text, line)).unwrap_err().to_string();
        assert!(e.contains("v_ref_states") && e.contains(needle), "{line}: {e}");
    }
}

#[test]
fn containment_is_proved_on_the_whole_reference_box_not_only_at_its_ends() {
    let (_, spec, f) = pendulum();
    let region = spec.region_at_t(0.5); // θ_r ∈ [−0.5, 0.5]
                                        // Tracking |e_i| ≤ 0.2 needs P(θ_r) ⪰ 25 I for every θ_r in the box.
    let good = isotropic(&f, 30.0, 40.0);
    assert!(quadratic_proved(&f, &good, &region));
    assert!(quadratic_margins(&f, &good, &region).iter().all(|(_, m)| *m > 0.0));
    // 20 + 40θ_r² is 30 at both ends of the box but 20 < 25 at θ_r = 0: a check at the ends
    // would pass it.
    let bad = isotropic(&f, 20.0, 40.0);
    for end in [-0.5, 0.5] {
        let p = f.matrix_of(&f.v_at_reference(&bad, &[("theta_r".into(), end)]));
        assert!(p[(0, 0)] > 25.0 && p[(1, 1)] > 25.0);
    }
    assert!(!quadratic_proved(&f, &bad, &region));
    let worst = quadratic_margins(&f, &bad, &region).iter().map(|(_, m)| *m).fold(f64::INFINITY, f64::min);
    assert!((worst - (20.0 - 25.0)).abs() < 1e-9, "the grid includes θ_r = 0: {worst}");
    // Just inside: 25.001 at θ_r = 0 is proved, 24.999 is not.
    assert!(quadratic_proved(&f, &isotropic(&f, 25.001, 40.0), &region));
    assert!(!quadratic_proved(&f, &isotropic(&f, 24.999, 40.0), &region));
}

#[test]
fn degree_v_ref_is_refused_where_it_cannot_apply() {
    // The scalar fixture's x_r occurs in no error equation (ė = u + d − u_r).
    let scalar = include_str!("../../../tests/fixtures/scalar.toml");
    let system = with_key(scalar, "degree_v_ref = 2");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let e = Formulation::new(&system, &spec).unwrap_err().to_string();
    assert!(e.contains("degree_v_ref") && e.contains("nothing to depend on"), "{e}");
    let e = SynthesisSpec::from_system(&with_key(scalar, "degree_v_ref = 3")).unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].degree_v_ref: 3 must be in 0..=2"), "{e}");
    let stopping = std::fs::read_to_string(examples("bicycle_stopping.toml")).unwrap();
    let e = SynthesisSpec::from_system(&with_key(&stopping, "degree_v_ref = 1")).unwrap_err().to_string();
    assert!(e.contains("time-varying"), "{e}");
}

#[test]
fn a_reference_dependent_v_certifies_more_and_the_closed_loop_respects_it() {
    let plain = System::from_toml_str(DRIFT).unwrap();
    let rich = with_key(DRIFT, "degree_v_ref = 2");
    let run = |system: &System| {
        let spec = SynthesisSpec::from_system(system).unwrap();
        synthesize(system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap()
    };
    let (a, b) = (run(&plain), run(&rich));
    let (pa, pb) = (a.p_certified.unwrap(), b.p_certified.unwrap());
    println!("P constant: p = {pa:.4}; P(x_r): p = {pb:.4}");
    // The reference-free stage ran first and certified what the plain spec does; P(x_r) won.
    assert!(
        b.choices.iter().any(|c| c
            .starts_with(&format!("V̂ reference-dependent: it certifies p = {pb:.4}, the reference-free V̂ {pa:.4}"))),
        "{:?}",
        b.choices
    );
    let g = b.generator.expect("certified");
    assert!(g.v.depends_on("x_r"), "V̂ = {}", g.v);
    assert!(g.certificate.is_certified() && g.certificate.sos_check_passed);
    // Measured 0.6406 against 0.6836; the bisection's tolerance is 0.005.
    assert!(pb > pa + 0.02, "P(x_r) certified {pb}, P constant {pa}");
    // The containment holds on the certified region, rigorously …
    let spec = SynthesisSpec::from_system(&rich).unwrap();
    let f = Formulation::new(&rich, &spec).unwrap();
    assert!(quadratic_proved(&f, &g.v, &spec.region_at_t(pb)));
    // … and the true closed loop stays in {V̂(e, x_r) ≤ 1} along references that move.
    let opts = funnel_core::VerifyOptions { trials: 500, ..Default::default() };
    let report = funnel_core::verify(&g, &rich, &opts).unwrap();
    assert!(report.passed(), "{report:?}");
    let back = funnel_core::FunnelGenerator::from_json(&g.to_json()).unwrap();
    assert_eq!(back, g);
}

#[test]
fn v_ref_states_outside_the_error_dynamics_run_and_the_reference_free_v_is_kept_on_a_tie() {
    // The scalar fixture: ė = u + d − u_r has no x_r, so only `v_ref_states` can make V̂ depend
    // on it; its rate ẋ_r = u_r enters the decrease, x_r joins both conditions with its box.
    // (The drift test above checks a reference-dependent V̂ that wins, end to end.)
    // Over the fixture's x_r ∈ [−5, 5] the unscaled monomials (x_r⁴ up to 625) leave Gram
    // margins near 4·10⁻⁵, below min_gram_margin, and nothing above p = 0.23 is robust; the
    // unit box keeps them clear.
    let scalar = include_str!("../../../tests/fixtures/scalar.toml").replace("x_r = [-5, 5]", "x_r = [-1, 1]");
    assert!(scalar.contains("x_r = [-1, 1]"));
    let system = with_key(&scalar, "degree_v_ref = 2\nv_ref_states = [\"x_r\"]");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    assert_eq!(
        (f.vref_vars.as_slice(), f.rate_vars.as_slice()),
        (["x_r".to_string()].as_slice(), ["x_r".to_string()].as_slice())
    );
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    let p = r.p_certified.expect("certified");
    println!("scalar with V̂(e, x_r): p = {p:.4}, {} SDPs, V̂ = {}", r.sdps.len(), r.generator.as_ref().unwrap().v);
    // Every |u_r| < 1 − 0.3 is trackable (the fixture's header), none above; the default
    // bisection tolerance is 0.005 and the feasibility margin costs a little more.
    assert!((0.6..0.7).contains(&p), "p = {p}");
    // Both stages certify the same p (x_r changes nothing here), so the generator keeps the
    // reference-free V̂, and the chosen line gives both.
    let line = r.choices.iter().find(|c| c.starts_with("V̂ reference-free: it certifies p = ")).expect("a chosen line");
    let rich = line.split("the reference-dependent V̂ ").nth(1).and_then(|t| t.split(' ').next()).unwrap();
    assert_eq!(rich.parse::<f64>().unwrap(), (p * 1e4).round() / 1e4, "{line}");
    let g = r.generator.expect("certified");
    assert!(g.certificate.is_certified() && g.certificate.sos_check_passed);
    assert_eq!(g.certificate.check, Some(funnel_core::generator::SosCheckLevel::Rigorous));
    let opts = funnel_core::VerifyOptions { trials: 500, ..Default::default() };
    let report = funnel_core::verify(&g, &system, &opts).unwrap();
    assert!(report.passed(), "{report:?}");

    // `simpler_first = false`: only the V̂ asked for, with the reference-dependent stage's own
    // bracket and SDPs.
    let only = with_key(&scalar, "degree_v_ref = 2\nv_ref_states = [\"x_r\"]\nsimpler_first = false");
    let spec = SynthesisSpec::from_system(&only).unwrap();
    let o = synthesize(&only, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap();
    assert!(o.choices.iter().all(|c| !c.starts_with("V̂ reference-")), "{:?}", o.choices);
    assert_eq!(format!("{:.4}", o.p_certified.unwrap()), rich, "{line}");
    assert!(o.sdps.len() < r.sdps.len(), "{} against {}", o.sdps.len(), r.sdps.len());
    let g = o.generator.expect("certified");
    assert!(g.certificate.is_certified() && funnel_core::verify(&g, &only, &opts).unwrap().passed());
}
