//! Unit tests of the check, on the double integrator with a funnel certified by hand: the
//! outcomes of whole checks, and the references a trial draws.

use super::trial::TrialPlan;
use super::{verify, verify_and_record, VerifyOptions};
use crate::error::CoreError;
use crate::generator::{Certificate, FunnelGenerator, SystemRef, GENERATOR_FORMAT};
use crate::interval::{Interval, NamedBox};
use crate::polynomial::Polynomial;
use crate::region::Region;
use crate::spec::ErrorMapKind;
use crate::system::System;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The double integrator with the LQR funnel (Q = I, R = 1): `P = [[√3, 1], [1, √3]]`,
/// `K = [1, √3]`. The error dynamics are exactly `ė = (A − BK)e`, so `V̇ = −eᵀ(Q + KᵀK)e < 0`
/// everywhere; the input `u_r − Ke` stays in `|u| ≤ 1` for `|u_r| ≤ 0.5` when
/// `max_{V ≤ β} |Ke| = √(β·KP⁻¹Kᵀ) = √(√3 β) ≤ 0.5`, i.e. `β ≤ 0.1443`. A certificate by
/// hand, so the check must see no escape.
fn lqr_generator(v: Polynomial, beta: f64) -> FunnelGenerator {
    let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
    let k = &(&Polynomial::var("u_r") - &e0) - &(3f64.sqrt() * &e1);
    FunnelGenerator {
        format: GENERATOR_FORMAT.into(),
        name: "di-lqr".into(),
        system: SystemRef { name: "double_integrator".into(), spec: String::new() },
        error: ErrorMapKind::Difference,
        state_vars: vec!["x".into(), "v".into()],
        input_vars: vec!["u".into()],
        ref_state_vars: vec!["x_r".into(), "v_r".into()],
        ref_input_vars: vec!["u_r".into()],
        error_vars: vec!["e_x".into(), "e_v".into()],
        disturbance_vars: vec![],
        time_varying: false,
        horizon: None,
        v,
        beta,
        k: vec![k],
        region: Region::constant(&NamedBox::new().with("v_r", -1.0, 1.0).unwrap().with("u_r", -0.5, 0.5).unwrap()),
        input_bounds: vec![Interval::new(-1.0, 1.0)],
        disturbance_bounds: vec![],
        tracking_bounds: vec![Some(Interval::new(-0.4, 0.4)), Some(Interval::new(-0.4, 0.4))],
        certificate: Certificate::default(),
        extra: Default::default(),
    }
}

fn lqr_v() -> Polynomial {
    let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
    let r3 = 3f64.sqrt();
    &(&(r3 * &e0.pow(2)) + &(2.0 * &(&e0 * &e1))) + &(r3 * &e1.pow(2))
}

fn opts(trials: u64, threads: usize) -> VerifyOptions {
    VerifyOptions { trials, threads, duration: 2.0, ..VerifyOptions::default() }
}

#[test]
fn a_true_funnel_has_no_escapes() {
    let sys = System::builtin("double_integrator").unwrap();
    let mut g = lqr_generator(lqr_v(), 0.14);
    let r = verify_and_record(&mut g, &sys, &opts(200, 0)).unwrap();
    assert!(r.passed(), "{r:?}");
    assert_eq!(r.clipped_samples, 0, "K̂ stays within U inside the funnel");
    // Trials start on the boundary: the level starts at 1 and only decreases.
    assert!(r.result.max_level > 0.999 && r.result.max_level <= 1.0 + 1e-6, "{}", r.result.max_level);
    assert_eq!(g.certificate.monte_carlo.as_ref().unwrap().trials, 200);
}

#[test]
fn a_wrong_funnel_is_caught() {
    // V = e_x² + 0.1 e_v² is not a Lyapunov function of the closed loop:
    // V̇ = 1.8 e_x e_v − 0.35 e_v², positive on part of every level set.
    let sys = System::builtin("double_integrator").unwrap();
    let (e0, e1) = (Polynomial::var("e_x"), Polynomial::var("e_v"));
    let bad_v = &e0.pow(2) + &(0.1 * &e1.pow(2));
    let g = lqr_generator(bad_v, 0.02);
    let r = verify(&g, &sys, &opts(100, 0)).unwrap();
    assert!(r.result.funnel_escapes > 10, "{r:?}");
    let esc = r.first_escape.unwrap();
    assert!(esc.left_funnel && esc.level > 1.0);
}

#[test]
fn a_raised_cancel_flag_stops_verification() {
    let g = lqr_generator(lqr_v(), 0.14);
    let sys = System::builtin("double_integrator").unwrap();
    let cancel = crate::cancel::CancelFlag::new();
    let o = VerifyOptions { cancel: Some(cancel.clone()), ..opts(50, 2) };
    assert!(verify(&g, &sys, &o).is_ok(), "not raised: runs to the end");
    cancel.cancel();
    assert!(matches!(verify(&g, &sys, &o), Err(CoreError::Interrupted)));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let sys = System::builtin("double_integrator").unwrap();
    let g = lqr_generator(lqr_v(), 0.14);
    let a = verify(&g, &sys, &opts(20, 1)).unwrap();
    let b = verify(&g, &sys, &opts(20, 2)).unwrap();
    assert_eq!(a.result, b.result);
    assert_eq!(a.truncated_references, b.truncated_references);
}

#[test]
fn references_stay_in_the_region() {
    let sys = System::builtin("double_integrator").unwrap();
    let g = lqr_generator(lqr_v(), 0.14);
    let o = opts(1, 1);
    let plan = TrialPlan::new(&g, &sys, &o).unwrap();
    for trial in 0..50 {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        rng.set_stream(trial);
        let (xr0, refs, _) = plan.reference(&mut rng).unwrap();
        let tr = crate::simulate::simulate_reference(&sys, &xr0, &refs, 1e-3).unwrap();
        for k in 0..tr.len() {
            let (v, u) = (tr.ref_state(k)[1], tr.ref_input(k)[0]);
            assert!((-1.0 - 1e-9..=1.0 + 1e-9).contains(&v), "v_r = {v}");
            assert!((-0.5..=0.5).contains(&u), "u_r = {u}");
        }
    }
}

#[test]
fn time_varying_generators_run_their_horizon_inside_shrinking_bounds() {
    // V = (1 + 0.1 t)·eᵀPe: V̇ = 0.1 eᵀPe − (1 + 0.1t) eᵀ(Q + KᵀK)e < 0 because
    // λ_min(Q + KᵀK) ≈ 1.0 > 0.1·λ_max(P) ≈ 0.27; its level sets lie inside the LQR ones,
    // so the input bound still holds. u_r is bounded by ±0.5(1 − t) on [0, 1].
    use crate::region::{RegionBound, TimePolynomial};
    let sys = System::builtin("double_integrator").unwrap();
    let mut g = lqr_generator(&(&Polynomial::constant(1.0) + &(0.1 * &Polynomial::var("t"))) * &lqr_v(), 0.14);
    g.time_varying = true;
    g.horizon = Some(1.0);
    g.region = Region::new(
        vec![RegionBound {
            name: "u_r".into(),
            lower: TimePolynomial(vec![-0.5, 0.5]),
            upper: TimePolynomial(vec![0.5, -0.5]),
        }],
        Some(1.0),
    )
    .unwrap();
    let o = opts(100, 0);
    let r = verify(&g, &sys, &o).unwrap();
    assert!(r.passed(), "{r:?}");
    let plan = TrialPlan::new(&g, &sys, &o).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (_, refs, _) = plan.reference(&mut rng).unwrap();
    assert!((refs.duration() - 1.0).abs() < 1e-9, "runs the whole horizon");
    let mut t = 0.0;
    for (dur, u) in refs.segments() {
        // Constant on the segment and inside the bounds at its end, where they are tightest.
        assert!(u[0].abs() <= 0.5 * (1.0 - (t + dur)) + 1e-12, "u_r = {} on [{t}, {}]", u[0], t + dur);
        t += dur;
    }
}

#[test]
fn references_are_not_cut_short_in_a_tight_viability_kernel() {
    // x_r ∈ [−0.5, 0.5], v_r ∈ [−1, 1], |u_r| ≤ 0.566: from full speed the reference cannot
    // stop inside, so only a lens of states is viable and random inputs alone get trapped.
    let sys = System::builtin("double_integrator").unwrap();
    let mut g = lqr_generator(lqr_v(), 0.14);
    g.region = Region::constant(
        &NamedBox::new()
            .with("x_r", -0.5, 0.5)
            .unwrap()
            .with("v_r", -1.0, 1.0)
            .unwrap()
            .with("u_r", -0.566, 0.566)
            .unwrap(),
    );
    let o = VerifyOptions { duration: 3.0, ..opts(1, 1) };
    let plan = TrialPlan::new(&g, &sys, &o).unwrap();
    for trial in 0..100 {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        rng.set_stream(trial);
        let (xr0, refs, truncated) = plan.reference(&mut rng).unwrap();
        assert!(!truncated, "trial {trial} was cut short");
        let tr = crate::simulate::simulate_reference(&sys, &xr0, &refs, 1e-3).unwrap();
        for k in 0..tr.len() {
            let x = tr.ref_state(k)[0];
            assert!((-0.5 - 1e-9..=0.5 + 1e-9).contains(&x), "trial {trial}: x_r = {x}");
        }
    }
}

#[test]
fn mismatched_system_and_bad_options_are_errors() {
    let g = lqr_generator(lqr_v(), 0.14);
    let pendulum = System::builtin("pendulum").unwrap();
    assert!(verify(&g, &pendulum, &opts(1, 1)).unwrap_err().to_string().contains("pendulum"));
    let sys = System::builtin("double_integrator").unwrap();
    let bad = VerifyOptions { dt: f64::NAN, ..opts(1, 1) };
    assert!(verify(&g, &sys, &bad).is_err());
    assert!(verify(&g, &sys, &opts(0, 1)).is_err());
}

#[test]
fn the_result_records_the_duration_and_progress_counts_every_run() {
    let g = lqr_generator(lqr_v(), 0.14);
    let sys = System::builtin("double_integrator").unwrap();
    let counter = Arc::new(AtomicU64::new(0));
    let o = VerifyOptions { progress: Some(counter.clone()), duration: 0.5, ..opts(7, 2) };
    let r = verify(&g, &sys, &o).unwrap();
    assert_eq!(r.result.duration, Some(0.5));
    assert_eq!(counter.load(Ordering::Relaxed), 7);
}
