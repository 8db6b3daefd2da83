//! Time-varying synthesis (finite horizon `T`): `V̂ = eᵀ(P₀ + tP₁)e`, K̂ and the multipliers
//! independent of `t`, region bounds affine in `t`, so every condition is affine in `t` and is
//! imposed at `t = 0` and `t = T` (`t` is not an SOS variable; docs/GUIDE.md §3).

use funnel_core::{verify, System, VerifyOptions};
use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};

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

/// A shell decrease of a time-varying generator (`funnel_synth::shell`): `∂V̂/∂t`
/// joins `V̇` and the condition holds at both ends of the horizon, so at every clock. On the
/// scalar task the disturbance keeps the error near the boundary, so only a high level
/// certifies; the rate holds at sampled points of the true closed loop at both ends of the
/// horizon and in between.
#[test]
fn a_time_varying_generator_gets_a_shell_that_holds_at_every_clock() {
    use funnel_synth::shell::certify_shell;
    let system = System::from_toml_str(SCALAR_TV).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let g = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |_| {}).unwrap().generator.unwrap();
    // The funnel is tight: the disturbance's offset reaches V̂ ≈ 0.9β (0.9 gets no certificate).
    let r = certify_shell(&system, &spec, &g, 0.95, &funnel_core::NamedBox::new(), &Default::default()).unwrap();
    let shell = r.shell.unwrap_or_else(|| panic!("{}", r.reason));
    assert!(shell.is_certified() && shell.rate > 0.0);
    let ev = g.evaluator().unwrap();
    let (dmax, horizon) = (0.3, 1.0);
    for i in 0..=20 {
        let t = horizon * i as f64 / 20.0;
        let ur_max = 0.6 * (1.0 - 0.5 * t);
        for j in 0..=40 {
            // Errors on the shell 0.95 ≤ V̂ ≤ 1 (V̂ = p(t) e²), both signs; every u_r and d corner.
            let s = 0.95f64.sqrt() + (1.0 - 0.95f64.sqrt()) * (j % 21) as f64 / 20.0;
            let e1 = (1.0 / ev.value(t, &[1.0], &[0.0]).unwrap()).sqrt();
            let e = if j > 20 { -s * e1 } else { s * e1 };
            for ur in [-ur_max, 0.0, ur_max] {
                for d in [-dmax, dmax] {
                    let mut u = [0.0];
                    ev.feedback(t, &[e], &[0.0], &[ur], &mut u).unwrap();
                    let edot = u[0].clamp(-1.0, 1.0) + d - ur;
                    let h = 1e-6;
                    let dvde =
                        (ev.value(t, &[e + h], &[0.0]).unwrap() - ev.value(t, &[e - h], &[0.0]).unwrap()) / (2.0 * h);
                    let dvdt =
                        (ev.value(t + h, &[e], &[0.0]).unwrap() - ev.value(t - h, &[e], &[0.0]).unwrap()) / (2.0 * h);
                    let vdot = dvde * edot + dvdt;
                    assert!(vdot <= -shell.rate * g.beta + 1e-6, "t = {t}, e = {e}, u_r = {ur}, d = {d}: {vdot}");
                }
            }
        }
    }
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
