//! Vehicle (bicycle, `planar_vehicle`) synthesis: the manoeuvring formulation, its sign
//! symmetry, and the block-diagonal Gram reduction.

use funnel_core::System;
use funnel_sos::SosSettings;
use funnel_synth::alternation::{attempt, Steps};
use funnel_synth::{problem, Formulation, SynthesisSpec};

fn bicycle() -> (System, SynthesisSpec) {
    let system = System::builtin("bicycle").unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    (system, spec)
}

#[test]
fn bicycle_formulation_drops_unrestricted_and_cancelled_variables() {
    let (system, spec) = bicycle();
    let f = Formulation::new(&system, &spec).unwrap();
    // x_r, y_r, θ_r never occur; u_r1 cancels with feed-forward; four remainders lump into two.
    assert_eq!(f.mvars, ["e_along", "e_cross", "e_theta", "e_v", "v_r", "u_r2", "dw_e_along", "dw_e_cross"]);
    assert_eq!(f.ivars.last().map(String::as_str), Some("u_r1"));
    let s = f.symmetry.as_ref().expect("the mirror symmetry");
    assert_eq!(s.generators.len(), 1, "{s:?}");
    assert_eq!(s.generators[0].flipped, ["e_cross", "e_theta", "u_r2", "dw_e_cross"]);
    assert_eq!(s.generators[0].input_odd, [false, true]);
    // η bounds: slide 0.05 plus the trig remainders over |e_θ| ≤ 0.3 (the independent
    // prototype of docs/REPRODUCTION.md: 0.0545).
    for (_, b, _) in &f.lumped {
        assert!(b.hi > 0.05 && b.hi < 0.061, "{b:?}");
    }
}

/// The lumped remainders of `ė_along` and `ė_cross` are the slide `v·d` turned by the heading
/// plus the trig remainders, `v·η` with `‖η‖ ≤ |d| + (remainders of sin, cos over |e_θ| ≤ 0.3)
/// ≈ 0.05 + 0.0045`: the ball's radius is that length (up to the enclosure's slack), well inside
/// the boxes' corner, and no point of the domain has a longer `η` (sampled on the true
/// dynamics: `η_i = (ė_i − F_i|_{ŵ = 0}) / (v_r + e_v)`, both equations being input-free).
#[test]
fn lumped_ball_bounds_the_slide_and_trig_remainders_by_their_length() {
    use rand::{Rng, SeedableRng};
    let (system, spec) = bicycle();
    let f = Formulation::new(&system, &spec).unwrap();
    let ball = f.lumped_ball.as_ref().expect("the ball of the two lumped remainders");
    let m: Vec<f64> = f.lumped.iter().map(|(_, b, _)| b.hi).collect();
    let corner = m.iter().map(|m| m * m).sum::<f64>().sqrt();
    assert!(ball.radius > 0.0545 && ball.radius < 0.06, "{}", ball.radius);
    assert!(ball.radius < 0.75 * corner, "{} against the corner {corner}", ball.radius);
    let names: Vec<&str> = ball.terms.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["dw_e_along", "dw_e_cross"]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut longest: f64 = 0.0;
    for _ in 0..20_000 {
        let e: Vec<f64> = (0..4).map(|_| rng.gen_range(-0.3..=0.3)).collect();
        let x_r = [0.0, 0.0, rng.gen_range(-3.2..3.2), rng.gen_range(0.5..=2.5)];
        let u_r = [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)];
        let d = [if rng.gen_bool(0.5) { 0.05 } else { rng.gen_range(-0.05..=0.05) }];
        let mut x = [0.0; 4];
        system.state_from_error(&e, &x_r, &mut x);
        let mut edot = [0.0; 4];
        system.error_derivative(&x, &x_r, &[0.0, 0.0], &d, &u_r, &mut edot);
        let mut point: Vec<(&str, f64)> = f.evars.iter().map(String::as_str).zip(e.iter().copied()).collect();
        point.extend([("v_r", x_r[3]), ("u_r1", u_r[0]), ("u_r2", u_r[1]), ("dw_e_along", 0.0), ("dw_e_cross", 0.0)]);
        let eta: Vec<f64> = (0..2).map(|i| (edot[i] - f.f0[i].eval_named(&point).unwrap()) / (x_r[3] + e[3])).collect();
        for (h, mi) in eta.iter().zip(&m) {
            assert!(h.abs() <= *mi, "|η| = {h} above its box {mi}");
        }
        let len = eta.iter().map(|h| h * h).sum::<f64>().sqrt();
        assert!(len <= ball.radius, "‖η‖ = {len} above the ball's radius {}", ball.radius);
        longest = longest.max(len);
    }
    // The bound is nearly reached: the slide alone is 0.05 at |d| = 0.05.
    assert!(longest > 0.049, "{longest}");
}

/// The exact symmetry reduction: the K̂ step with parity-blocked Grams (25 + 20) and symmetric
/// supports reaches the same γ as the unreduced program (one 45×45 Gram).
#[test]
fn symmetry_reduction_gives_the_same_gamma() {
    let (system, spec) = bicycle();
    let mut plain = spec.clone();
    plain.symmetry = false;
    let region = spec.region_at_t(0.5);
    let mut gammas = Vec::new();
    for s in [&spec, &plain] {
        let f = Formulation::new(&system, s).unwrap();
        let mut k = problem::KStep::new(&f, s, &SosSettings::default()).unwrap();
        k.set(&f.lqr_v, &region, -1e3).unwrap();
        let (sol, r) = k.solve().unwrap();
        println!("symmetry {}: γ = {}, {}", s.symmetry, r.gamma, sol.info().sizes);
        assert!(sol.info().sizes.psd_orders.contains(&if s.symmetry { 25 } else { 45 }));
        gammas.push(r.gamma);
    }
    assert!((gammas[0] - gammas[1]).abs() <= 1e-4 * gammas[1].abs().max(1.0), "{gammas:?}");
}

/// The manoeuvring synthesis at one region scale, p = 0.5 (u_r2 ∈ [−0.5, 0.5], v_r ∈ [0.5, 2.5],
/// u_r1 ∈ [−1, 1]): the same code path as `funnel synth examples/bicycle.toml`, which
/// certifies p = 0.668 by bisection (docs/BENCHMARKS.md); one attempt from the LQR start
/// certifies at 0.5 in a few SDPs.
#[test]
fn bicycle_manoeuvring_certifies_at_half_steering_range() {
    let (system, spec) = bicycle();
    let f = Formulation::new(&system, &spec).unwrap();
    let settings = SosSettings::default();
    let mut steps = Steps::new(&f, &spec, &settings, None).unwrap();
    let mut records = Vec::new();
    let out =
        attempt(&mut steps, &f, &spec, 0.5, std::slice::from_ref(&f.lqr_v), &mut records, &mut |ev| println!("{ev}"))
            .unwrap();
    let c = out.certified.expect("certified at p = 0.5");
    assert!(c.gamma < 0.0);
    assert!(c.margins.iter().all(|(_, m)| *m > 0.0));
    // K̂ is the total input: the feed-forward u_r1 (which the feedback never sees) is in it.
    assert!((c.k[0].coefficient_of(&[("u_r1", 1)]) - 1.0).abs() < 1e-12, "{}", c.k[0]);
}
