//! The shell-decrease certificate (`funnel_synth::shell`) on the pendulum's θ_r ≤ 0.9
//! generator (tests/fixtures/pendulum_theta09.json): a certified shell holds on the true
//! closed loop at sampled points, and where the error's steady offset reaches the shell no
//! decrease is reported, while the growth bound certified there holds on the true closed loop.

use funnel_core::generator::SosCheckLevel;
use funnel_core::{FunnelGenerator, NamedBox};
use funnel_sos::SosSettings;
use funnel_synth::shell::{certify_shell, certify_shell_claim, ShellClaim};
use funnel_synth::SynthesisSpec;
use rand::{Rng, SeedableRng};
use std::path::Path;

fn generator() -> FunnelGenerator {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/pendulum_theta09.json");
    FunnelGenerator::load(&root).unwrap()
}

#[test]
fn a_certified_shell_holds_on_the_true_closed_loop() {
    let g = generator();
    let system = g.system().unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let bx = NamedBox::new().with("theta_r", -0.1, 0.1).unwrap();
    let r = certify_shell(&system, &spec, &g, 0.5, &bx, &SosSettings::default()).unwrap();
    let shell = r.shell.expect("certified");
    assert!(shell.is_certified() && shell.check == SosCheckLevel::Rigorous);
    assert!(shell.rate > 0.0 && shell.rate <= r.best_rate.unwrap() + 1e-12, "{shell:?}");
    // Sampled: dV̂/dt on the true pendulum (no Taylor model) at random errors of the shell
    // 0.5 ≤ V̂ ≤ 1, references in the box and the region, is at most −rate. The SOS bound covers
    // every remainder, so the sampled maximum must not exceed it at all.
    let worst = sampled_max_vdot(&g, 0.5, 0.1);
    assert!(worst <= -shell.rate * g.beta, "sampled max dV/dt {worst} above −rate {}", -shell.rate);
}

/// The largest `dV̂/dt` of the true pendulum in closed loop over 20 000 random errors with
/// `level ≤ V̂/β ≤ 1`, references with `|θ_r| ≤ theta_max` and inputs in the region.
fn sampled_max_vdot(g: &FunnelGenerator, level: f64, theta_max: f64) -> f64 {
    let system = g.system().unwrap();
    let ev = g.evaluator().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let ur_max = g.region.bounds_at(2, 0.0).1;
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..20_000 {
        let dir = [rng.gen_range(-1.0..1.0f64), rng.gen_range(-1.0..1.0f64)];
        let e1 = funnel_core::boundary_point(&ev, &[0.0, 0.0], &dir).unwrap();
        let s = rng.gen_range(level..1.0).sqrt();
        let e = [e1[0] * s, e1[1] * s];
        let xr = [rng.gen_range(-theta_max..theta_max), rng.gen_range(-1.0..1.0)];
        let ur = [rng.gen_range(-ur_max..ur_max)];
        let x = [xr[0] + e[0], xr[1] + e[1]];
        let mut u = [0.0];
        ev.feedback(0.0, &e, &xr, &ur, &mut u).unwrap();
        let mut edot = [0.0; 2];
        system.error_derivative(&x, &xr, &u, &[], &ur, &mut edot);
        // ∇V̂·ė by central differences (V̂ is quadratic: exact up to rounding).
        let h = 1e-6;
        let grad: Vec<f64> = (0..2)
            .map(|i| {
                let (mut a, mut b) = (e, e);
                a[i] += h;
                b[i] -= h;
                (ev.value(0.0, &a, &xr).unwrap() - ev.value(0.0, &b, &xr).unwrap()) / (2.0 * h)
            })
            .collect();
        worst = worst.max(grad[0] * edot[0] + grad[1] * edot[1]);
    }
    worst
}

#[test]
fn no_shell_where_the_offset_reaches_it_and_bad_requests_are_refused() {
    let g = generator();
    let system = g.system().unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    // Over the whole region (|θ_r| ≤ 0.9) the steady error reaches V̂ ≈ 0.7β: nothing below it
    // can shrink.
    let r = certify_shell(&system, &spec, &g, 0.2, &NamedBox::new(), &SosSettings::default()).unwrap();
    assert!(r.shell.is_none());
    assert!(r.reason.contains("steady offset"), "{}", r.reason);
    // There, a growth bound is certified instead: dV̂/dt ≤ g·β with g at least the first solve's
    // optimum, and the true closed loop's sampled dV̂/dt never exceeds it.
    let grow = certify_shell_claim(
        &system,
        &spec,
        &g,
        0.2,
        &NamedBox::new(),
        ShellClaim::DecreaseOrGrowth,
        &SosSettings::default(),
    )
    .unwrap();
    let bound = grow.shell.expect("a growth bound is certified");
    assert!(bound.is_certified() && !bound.is_decrease(), "{bound:?}");
    assert!(bound.rate <= grow.best_rate.unwrap(), "{bound:?} {:?}", grow.best_rate);
    assert!((bound.level_after(0.3, 0.1) - (0.3 - bound.rate * 0.1).min(1.0)).abs() < 1e-15);
    let worst = sampled_max_vdot(&g, 0.2, 0.9);
    assert!(worst <= -bound.rate * g.beta, "sampled max dV/dt {worst} above the growth bound {}", -bound.rate);
    for (level, bx, why) in [
        (1.5, NamedBox::new(), "(0, 1)"),
        (0.5, NamedBox::new().with("e_theta", -0.1, 0.1).unwrap(), "not a reference variable"),
        (0.5, NamedBox::new().with("theta_r", 2.0, 3.0).unwrap(), "does not meet"),
    ] {
        let e = certify_shell(&system, &spec, &g, level, &bx, &SosSettings::default()).unwrap_err().to_string();
        assert!(e.contains(why), "{why}: {e}");
    }
}

/// Bounded work: the shell's SDP is sized before it is compiled and refused past the spec's
/// limits, naming the limit. (A generator with `V̂ = eᵀP(x_r)e` and degree-4 multipliers asked
/// for Gram blocks of order 205 here and was killed for memory before the check existed.)
#[test]
fn a_shell_sdp_past_the_size_limits_is_refused_before_it_is_built() {
    let g = generator();
    let system = g.system().unwrap();
    let mut spec = SynthesisSpec::from_system(&system).unwrap();
    spec.max_gram_order = 10;
    let e = certify_shell(&system, &spec, &g, 0.5, &NamedBox::new(), &SosSettings::default()).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, funnel_synth::SynthError::TooLarge(_)), "{e:?}");
    assert!(text.contains("max_gram_order") && text.contains("shell decrease"), "{text}");
}
