//! Funnel-generator synthesis: a known answer, failure paths, the pendulum with a
//! sampled decrease check along the true dynamics.
//!
//! Run: `cargo test -p funnel-synth --test synthesis --release -- --nocapture`

use funnel_core::{FunnelGenerator, System};
use funnel_synth::SynthError;
use funnel_synth::{synthesize, SynthesisOptions, SynthesisResult, SynthesisSpec};
use rand::{Rng, SeedableRng};

fn examples(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn run(system: &System, spec: &SynthesisSpec) -> SynthesisResult {
    let r = synthesize(system, spec, &SynthesisOptions::default(), &mut |ev| println!("{ev}")).unwrap();
    println!(
        "bracket {:?}, {} SDPs, total {:.2} s (SDPs {:.2} s)",
        r.bracket(),
        r.sdps.len(),
        r.total_time.as_secs_f64(),
        r.sdp_time().as_secs_f64()
    );
    r
}

/// `ẋ = u + d`, `|u| ≤ 1`, `|d| ≤ delta`, reference `ẋ_r = u_r`, tracking `|e| ≤ 0.2`,
/// `u_r ∈ p·[−1, 1]`.
fn scalar(delta: f64, extra: &str) -> System {
    System::from_toml_str(&format!(
        r#"
[system]
name = "scalar"
states = ["x"]
inputs = ["u"]
disturbances = ["d"]
error = "difference"
[system.dynamics]
x = "u + d"
[system.bounds]
u = [-1, 1]
d = [{lo}, {delta}]
[reference]
states = ["x_r"]
inputs = ["u_r"]
[reference.dynamics]
x_r = "u_r"
[synthesis]
tracking = {{ x = [-0.2, 0.2] }}
region_max = {{ x_r = [-5, 5], u_r = [-1, 1] }}
region_expand = {{ u_r = [-1, 1] }}
degree_k = 1
{extra}
"#,
        lo = -delta
    ))
    .unwrap()
}

/// The exact answer: on the funnel boundary `|e| = c` the disturbance must be beaten,
/// `k c > δ`, while `|u_r − k e| ≤ 1` needs `p + k c ≤ 1`: every `p < 1 − δ` is certifiable
/// and no `p ≥ 1 − δ` is (for any controller, not only linear ones: at `e = c`, `u_r = p`,
/// `d = δ`, `ė ≤ 0` needs `u ≤ p − δ`... and `u ≥ −1` on the other side, so `p + δ ≤ 1`).
#[test]
fn scalar_linear_system_matches_the_analytic_bound() {
    let delta = 0.3;
    let system = scalar(delta, "");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = run(&system, &spec);
    let exact = 1.0 - delta;
    let (lo, hi) = (r.p_certified.unwrap(), r.p_failed.unwrap());
    println!("certified p {lo}, failed p {hi}, analytic sup {exact}");
    assert!(lo < exact, "certified {lo} beyond the analytic bound {exact}: unsound");
    assert!(lo > exact - 2.0 * spec.bisection_tol - 0.005, "certified {lo}, analytic {exact}");
    assert!(hi - lo <= spec.bisection_tol + 1e-12);
    let g = r.generator.unwrap();
    assert!(g.certificate.is_certified());
    assert_eq!(g.region.bounds()[1].upper.0[0], lo);
}

#[test]
fn infeasible_spec_gives_no_certificate() {
    // The disturbance exceeds the input authority: no funnel at any p.
    let system = scalar(1.2, "");
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = run(&system, &spec);
    assert!(r.generator.is_none());
    assert!(r.p_certified.is_none());
    assert!(r.p_failed.unwrap() <= spec.bisection_tol);
    assert!(r.attempts.iter().all(|a| a.certified.is_none()));
}

#[test]
fn malformed_synthesis_tables_name_the_key() {
    for (extra, key) in [
        ("bogus = 1", "bogus"),
        ("degree_v = 3", "degree_v"),
        ("degree_v = 6", "degree_v"),
        ("degree_v = 4\nhorizon = 2.0", "degree_v"),
        ("bisection_tol = -1", "bisection_tol"),
        ("horizon = -1.0", "horizon"),
        ("max_iterations = 0", "max_iterations"),
    ] {
        let system = scalar(0.1, extra);
        match SynthesisSpec::from_system(&system) {
            Err(SynthError::Spec(m)) => {
                println!("{m}");
                assert!(m.contains(key), "{m}");
            }
            other => panic!("{extra}: expected an error naming `{key}`, got {other:?}"),
        }
    }
    let bad = System::from_toml_str(
        &scalar(0.1, "").spec.source.replace("tracking = { x = [-0.2, 0.2] }", "tracking = { y = [-0.2, 0.2] }"),
    )
    .unwrap();
    let e = SynthesisSpec::from_system(&bad).unwrap_err().to_string();
    assert!(e.contains("tracking.y"), "{e}");
}

/// Samples random admissible references and boundary points of the funnel and returns the
/// largest `dV̂/dt` along the **true** pendulum dynamics (exact sin) under `K̂`, and the largest
/// `|K̂|`.
fn sampled_decrease(system: &System, g: &FunnelGenerator, v: &funnel_core::Polynomial, n: usize) -> (f64, f64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let ev = g.evaluator().unwrap();
    let hull = g.region.hull();
    let p = {
        let mut g2 = g.clone();
        g2.v = v.clone();
        g2
    };
    let pv = p.v.clone();
    let (dvt, dvo) = (pv.derivative("e_theta"), pv.derivative("e_omega"));
    let mut worst = f64::NEG_INFINITY;
    let mut umax: f64 = 0.0;
    for _ in 0..n {
        let r: Vec<f64> = hull.iter().map(|(_, iv)| rng.gen_range(iv.lo..=iv.hi)).collect();
        let (xr, ur) = (&r[..2], &r[2..]);
        let a: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let dir = [a.cos(), a.sin()];
        let s = 1.0 / pv.eval_named(&[("e_theta", dir[0]), ("e_omega", dir[1])]).unwrap().sqrt();
        let e = [s * dir[0], s * dir[1]];
        let mut u = [0.0];
        ev.feedback(0.0, &e, xr, ur, &mut u).unwrap();
        umax = umax.max(u[0].abs());
        let x = [xr[0] + e[0], xr[1] + e[1]];
        let mut edot = [0.0; 2];
        system.error_derivative(&x, xr, &u, &[], ur, &mut edot);
        let pt = [("e_theta", e[0]), ("e_omega", e[1])];
        let vdot = dvt.eval_named(&pt).unwrap() * edot[0] + dvo.eval_named(&pt).unwrap() * edot[1];
        worst = worst.max(vdot);
    }
    (worst, umax)
}

#[test]
fn the_reproduced_theta_05_spec_certifies_more_than_the_built_in_one_with_a_robust_rigorous_certificate() {
    // examples/pendulum_cubic.toml (what `funnel reproduce` runs): cubic K̂, quadratic
    // input-limit multipliers, finer tolerances. Measured 0.7451 on one VM and 0.74365
    // ([0.74365, 0.74414], 75 SDPs) on another (an AMD EPYC, with this code and the code before
    // it alike: the bisection's path depends on the floating point of the machine's BLAS); the
    // built-in spec's 0.738 and the quadratic K̂'s 0.7412 with the same tolerances are below
    // 0.743, and the limit of any funnel is about 0.75 (docs/REPRODUCTION.md), so the bound must
    // land in between.
    let system = System::load(&examples("pendulum_cubic.toml")).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = run(&system, &spec);
    let p = r.p_certified.unwrap();
    assert!((0.743..0.755).contains(&p), "certified u_r bound {p}");
    let g = r.generator.expect("certified");
    assert_eq!(g.certificate.check, Some(funnel_core::generator::SosCheckLevel::Rigorous));
    let smallest = r.margins.iter().map(|(_, m)| *m).fold(f64::INFINITY, f64::min);
    assert!(smallest >= spec.min_gram_margin, "smallest margin {smallest}");
    let opts = funnel_core::VerifyOptions { trials: 300, ..Default::default() };
    let report = funnel_core::verify(&g, &system, &opts).unwrap();
    assert!(report.passed(), "{report:?}");
}

#[test]
fn a_failure_far_from_a_certificate_is_retried_from_the_certificate_below_it() {
    // With two threads the first round tries p = 0.5 and 1 from the LQR start, the second 2/3
    // and 5/6 from the certificate at 0.5; 2/3 fails far from a certificate (γ above the shape
    // search's gap), and the bracket below it closes at 0.6646. Closing there reported 0.665
    // (docs/BENCHMARKS.md, before the retry); tried again from the certificate at 0.6646, 2/3
    // certifies and the bisection goes on to the one-thread result's neighbourhood (0.738).
    let system = System::load(&examples("pendulum.toml")).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let options = SynthesisOptions { threads: Some(2), ..Default::default() };
    let mut retried = Vec::new();
    let r = synthesize(&system, &spec, &options, &mut |ev| {
        if let funnel_synth::ProgressEvent::Retry { p, from, .. } = ev {
            println!("{ev}");
            assert!(from < p, "a retry starts below the scale it retries");
            retried.push(*p);
        }
    })
    .unwrap();
    println!("two threads: bracket {:?}, {} SDPs", r.bracket(), r.sdps.len());
    let twice: Vec<_> = r
        .attempts
        .iter()
        .enumerate()
        .filter(|(i, a)| a.certified.is_some() && r.attempts[..*i].iter().any(|b| b.p == a.p && b.certified.is_none()))
        .map(|(_, a)| a.p)
        .collect();
    assert!(!twice.is_empty(), "no failed scale certified on its retry");
    assert!(twice.iter().all(|p| retried.contains(p)), "a retry was not announced: {twice:?} against {retried:?}");
    let p = r.p_certified.unwrap();
    assert!(p > 0.73, "two threads certified only {p}");
    assert!(r.generator.expect("certified").certificate.is_certified());
}

#[test]
fn pendulum_theta_05_certifies_and_decreases_along_the_true_dynamics() {
    let system = System::load(&examples("pendulum.toml")).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    let r = run(&system, &spec);
    let g = r.generator.clone().expect("certified");
    println!("region {:?}\nV = {}\nK = {}\nmargins {:?}", r.region, g.v, g.k[0], r.margins);
    // The paper reports u_r ∈ [−0.7, 0.7]. The alternation alone stalls at 0.566 (the V̂ step
    // barely moves V̂); the search over V̂'s shape reaches 0.738 (docs/REPRODUCTION.md).
    let p = r.p_certified.unwrap();
    assert!(p >= 0.7, "certified u_r bound {p}: below the paper's 0.7");
    assert!(r.attempts.iter().any(|a| a.reason.contains("shape search")), "the shape search never ran");
    assert!(g.certificate.is_certified() && g.certificate.sos_check_passed);
    assert!(g.certificate.gamma.unwrap() < 0.0);
    let (worst, umax) = sampled_decrease(&system, &g, &g.v, 20_000);
    println!("true dynamics: max dV/dt on the boundary {worst:.4e}, max |K| {umax:.4}");
    assert!(worst < 0.0, "V̂ increases somewhere on the boundary: {worst}");
    assert!(umax <= 1.15, "K̂ exceeds the input limit: {umax}");
    // A perturbed V̂ (the cross term flipped) is not a funnel for this K̂: the check catches it.
    let bad = g.v.map_coefficients(|m, c| if m.exponents().iter().all(|&a| a == 1) { -c } else { c });
    let (worst_bad, _) = sampled_decrease(&system, &g, &bad, 20_000);
    println!("perturbed V: max dV/dt on its boundary {worst_bad:.4e}");
    assert!(worst_bad > 0.0, "the sampled check missed a perturbed V̂");
    // … and the Monte Carlo check (`funnel_core::verify`, docs/GUIDE.md §4) catches it too,
    // while passing the real one.
    let opts = funnel_core::VerifyOptions { trials: 300, ..Default::default() };
    let good = funnel_core::verify(&g, &system, &opts).unwrap();
    assert!(good.passed(), "{good:?}");
    let mut perturbed = g.clone();
    perturbed.v = bad;
    let caught = funnel_core::verify(&perturbed, &system, &opts).unwrap();
    println!("perturbed V: {:?}", caught.result);
    assert!(caught.result.funnel_escapes > 0, "verify missed a perturbed V̂: {:?}", caught.result);
    // The file round-trips.
    let back = FunnelGenerator::from_json(&g.to_json()).unwrap();
    assert_eq!(back, g);
}
