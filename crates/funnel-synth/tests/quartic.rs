//! A quartic `V̂` (`degree_v = 4`): its containment is proved by SOS certificates of its own, a
//! synthesis with it certifies a funnel the closed loop respects, and a funnel that is not
//! contained is refused.
//!
//! Run: `cargo test --release -p funnel-synth --test quartic`

use funnel_core::{Polynomial, System};
use funnel_sos::settings::SosSettings;
use funnel_synth::containment::quartic_checked;
use funnel_synth::problem::Formulation;
use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};

const DRIFT: &str = include_str!("../../../tests/fixtures/quadratic_drift.toml");
const SCALAR: &str = include_str!("../../../tests/fixtures/scalar.toml");

fn with_key(text: &str, line: &str) -> System {
    System::from_toml_str(&format!("{text}\n{line}\n")).unwrap()
}

fn run(system: &System) -> funnel_synth::SynthesisResult {
    let spec = SynthesisSpec::from_system(system).unwrap();
    synthesize(system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap()
}

#[test]
fn a_quartic_synthesis_keeps_the_quadratic_v_when_that_already_holds_the_whole_region() {
    // ẋ = u + d tracks every |u_r| < 0.7; with region_max |u_r| ≤ 0.5 the quadratic V̂
    // certifies p_max, and a quartic V̂ cannot certify more: it is not tried.
    let text = SCALAR
        .replace("region_max = { x_r = [-5, 5], u_r = [-1, 1] }", "region_max = { x_r = [-5, 5], u_r = [-0.5, 0.5] }");
    let quartic = with_key(&text, "degree_v = 4");
    let r = run(&quartic);
    // (p_max = 0.5: the region's expansion reaches region_max there.)
    assert_eq!(r.p_certified, Some(SynthesisSpec::from_system(&quartic).unwrap().p_max));
    let g = r.generator.expect("certified");
    assert_eq!(g.v.degree(), 2, "V̂ = {}", g.v);
    assert!(g.certificate.is_certified());
    assert!(r.choices.iter().any(|c| c.contains("was not tried")), "{:?}", r.choices);
    // Every SDP was the quadratic's.
    let plain = run(&System::from_toml_str(&text).unwrap());
    assert_eq!(r.sdps.len(), plain.sdps.len());
    assert_eq!(g.v, plain.generator.unwrap().v);
}

#[test]
fn a_quartic_v_certifies_more_on_the_quadratic_drift_and_the_closed_loop_respects_it() {
    // ẋ = x²/2 + u: the error dynamics are not odd in e, and a V̂ with e³ and e⁴ terms fits
    // the funnel to them.
    let plain = System::from_toml_str(DRIFT).unwrap();
    let quartic = with_key(DRIFT, "degree_v = 4");
    let (a, b) = (run(&plain), run(&quartic));
    let (pa, pb) = (a.p_certified.unwrap(), b.p_certified.unwrap());
    println!("V̂ quadratic: p = {pa:.4}; V̂ quartic: p = {pb:.4}");
    let g = b.generator.expect("certified");
    assert_eq!(g.v.degree(), 4, "V̂ = {}", g.v);
    assert!(g.certificate.is_certified() && g.certificate.sos_check_passed);
    assert_eq!(g.certificate.check, Some(funnel_core::generator::SosCheckLevel::Rigorous));
    // Measured 0.6406 against 0.6914; the bisection's tolerance is 0.005.
    assert!(pb > pa + 0.03, "quartic certified {pb}, quadratic {pa}");
    // The quartic synthesis ran the quadratic first (its SDPs are counted) and says which V̂
    // it kept.
    assert!(b.sdps.len() > a.sdps.len(), "{} SDPs against {}", b.sdps.len(), a.sdps.len());
    assert!(b.choices.iter().any(|c| c.starts_with("V̂ quartic: it certifies")), "{:?}", b.choices);
    // The containment certificates are recorded with the others.
    let spec = SynthesisSpec::from_system(&quartic).unwrap();
    let f = Formulation::new(&quartic, &spec).unwrap();
    let (margins, proved, _) = quartic_checked(&f, &g.v, &SosSettings::default()).unwrap();
    assert!(proved, "{margins:?}");
    assert!(
        margins.iter().any(|(n, _)| n == "tracking e_x") && margins.iter().any(|(n, _)| n == "V positive definite")
    );
    // The funnel is inside the tracking box: V̂ ≥ 1 at both ends of it.
    let ev = g.evaluator().unwrap();
    for e in [-0.2, 0.2] {
        assert!(ev.value(0.0, &[e], &[0.0]).unwrap() >= 1.0);
    }
    // The true closed loop stays in {V̂ ≤ 1} along references that move.
    let opts = funnel_core::VerifyOptions { trials: 500, ..Default::default() };
    let report = funnel_core::verify(&g, &quartic, &opts).unwrap();
    assert!(report.passed(), "{report:?}");
    let back = funnel_core::FunnelGenerator::from_json(&g.to_json()).unwrap();
    assert_eq!(back, g);
}

#[test]
fn a_quartic_v_that_leaves_the_tracking_box_is_not_proved() {
    let system = with_key(DRIFT, "degree_v = 4");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let f = Formulation::new(&system, &spec).unwrap();
    let e = Polynomial::var("e_x");
    let v = |a: f64| (&(&e * &e) * a + &(&e.pow(4) * 100.0)).with_vars(&f.evars).unwrap();
    let settings = SosSettings::default();
    // V̂ = 10e² + 100e⁴ is 0.56 at e = 0.2: the funnel leaves the tracking box |e| ≤ 0.2.
    assert!(!quartic_checked(&f, &v(10.0), &settings).unwrap().1);
    // The proof's condition is V̂ − e²/c² = (a − 25)e² + 100e⁴ ≥ 0 everywhere (c = 0.2): it
    // holds by 10⁻³e² at a = 25.001 and fails near e = 0 at a = 24.999, although that funnel
    // is still inside the box (V̂(0.2) = 1.16) — the condition is sufficient, not necessary.
    assert!(quartic_checked(&f, &v(25.001), &settings).unwrap().1);
    assert!(!quartic_checked(&f, &v(24.999), &settings).unwrap().1);
}

#[test]
fn degree_v_4_is_refused_where_it_is_not_implemented() {
    let e = SynthesisSpec::from_system(&with_key(DRIFT, "degree_v = 4\ndegree_v_ref = 1")).unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].degree_v:") && e.contains("degree_v_ref"), "{e}");
    let stopping =
        std::fs::read_to_string(format!("{}/../../examples/bicycle_stopping.toml", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .replace("degree_v = 2", "degree_v = 4");
    let e = SynthesisSpec::from_system(&System::from_toml_str(&stopping).unwrap()).unwrap_err().to_string();
    assert!(e.starts_with("[synthesis].degree_v:") && e.contains("time-varying"), "{e}");
}

#[test]
fn the_quartic_pendulum_example_builds_within_the_size_limits() {
    // examples/pendulum_quartic.toml (the solve takes minutes; its result is the fixture
    // tests/fixtures/pendulum_theta05_quartic.json): it parses, its formulation has V̂ of
    // degree 4 in the errors, and its SDPs pass the size limits.
    let text = std::fs::read_to_string(format!("{}/../../examples/pendulum_quartic.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap();
    let system = System::from_toml_str(&text).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    assert_eq!((spec.degree_v, spec.degree_input_multiplier), (4, 2));
    let f = Formulation::new(&system, &spec).unwrap();
    assert_eq!(f.degree_v, 4);
    let size = funnel_synth::SizeEstimate::new(&f, &spec);
    assert!(size.largest_gram.0 <= 150, "{size:?}");
}
