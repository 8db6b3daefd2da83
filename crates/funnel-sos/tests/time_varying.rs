//! Time-varying synthesis (finite horizon `T`): `V̂ = eᵀ(P₀ + tP₁)e`, K̂ and the multipliers
//! independent of `t`, region bounds affine in `t`, so every condition is affine in `t` and is
//! imposed at `t = 0` and `t = T` (`t` is not an SOS variable; docs/GUIDE.md §3).

use funnel_core::{verify, System, VerifyOptions};
use funnel_sos::synthesis::{synthesize, SynthesisOptions, SynthesisSpec};

const SCALAR_TV: &str = r#"
[system]
name = "scalar_tv"
states = ["x"]
inputs = ["u"]
disturbances = ["d"]
error = "difference"
[system.dynamics]
x = "u + d"
[system.bounds]
u = [-1, 1]
d = [-0.3, 0.3]
[reference]
states = ["x_r"]
inputs = ["u_r"]
[reference.dynamics]
x_r = "u_r"
[synthesis]
tracking = { x = [-0.2, 0.2] }
horizon = 1.0
region_max = { x_r = [-5, 5], u_r = ["-0.6*(1 - 0.5*t)", "0.6*(1 - 0.5*t)"] }
degree_k = 1
"#;

/// `ẋ = u + d`, `|u| ≤ 1`, `|d| ≤ 0.3`, reference `ẋ_r = u_r` with the shrinking region
/// `|u_r| ≤ 0.6(1 − t/2)` on `[0, 1]`; tracking `|e| ≤ 0.2`. Every bound is inside the
/// time-invariant analytic limit `|u_r| < 1 − δ = 0.7`, so it must certify.
#[test]
fn scalar_time_varying_synthesis_certifies_and_verifies() {
    let system = System::from_toml_str(SCALAR_TV).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    assert_eq!(spec.horizon, Some(1.0));
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |ev| println!("{ev}")).unwrap();
    let g = r.generator.expect("certified");
    assert!(g.time_varying);
    assert_eq!(g.horizon, Some(1.0));
    assert!(g.certificate.is_certified());
    let ur = g.region.bounds().iter().find(|b| b.name == "u_r").unwrap();
    assert_eq!(ur.upper.0, vec![0.6, -0.3]);
    let report = verify(&g, &system, &VerifyOptions { trials: 500, ..Default::default() }).unwrap();
    println!("{report:?}");
    assert_eq!(report.result.funnel_escapes, 0);
    assert_eq!(report.result.tracking_escapes, 0);
}

/// The paper's stopping task (docs/REPRODUCTION.md, `examples/bicycle_stopping.toml`): horizon T = 1,
/// `v_r ∈ [1, 2](1 − t)`, `u_r1 ∈ [−2, −1]`, `u_r2 ∈ [−0.5, 0.5](1 − t)`: certified on the whole
/// region, with both ends of the horizon checked, and no escape in the true closed loop.
#[test]
fn vehicle_stopping_certifies_on_the_whole_region_and_verifies() {
    let path = format!("{}/../../examples/bicycle_stopping.toml", env!("CARGO_MANIFEST_DIR"));
    let system = System::load(&path).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |ev| println!("{ev}")).unwrap();
    let g = r.generator.expect("certified");
    assert_eq!(r.p_certified, Some(spec.p_max));
    assert!(g.time_varying && g.certificate.is_certified());
    // V̂ really depends on t (the funnel changes over the horizon), and both ends were checked.
    assert!(g.v.vars().iter().any(|v| v == "t") && g.v.depends_on("t"), "V = {}", g.v);
    for end in ["(t = 0)", "(t = 1)"] {
        assert!(r.margins.iter().any(|(n, m)| n.starts_with("decrease") && n.ends_with(end) && *m > 0.0), "{end}");
    }
    let report = verify(&g, &system, &VerifyOptions { trials: 400, ..Default::default() }).unwrap();
    println!("{report:?}");
    assert_eq!(report.truncated_references, 0, "references must run the whole horizon");
    assert_eq!(report.result.funnel_escapes, 0);
    assert_eq!(report.result.tracking_escapes, 0);
}

/// A time-varying bound that is not affine in t has no exact end-point formulation: it is
/// refused with a message naming the variable, not solved wrongly.
#[test]
fn a_bound_quadratic_in_t_is_refused() {
    let spec = SCALAR_TV
        .replace(r#"u_r = ["-0.6*(1 - 0.5*t)", "0.6*(1 - 0.5*t)"]"#, r#"u_r = ["-0.6*(1 - t^2)", "0.6*(1 - t^2)"]"#);
    assert_ne!(spec, SCALAR_TV);
    let system = System::from_toml_str(&spec).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let e = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("u_r") && e.contains("affine in t"), "{e}");
}
