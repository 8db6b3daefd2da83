#![allow(clippy::needless_range_loop)]
use super::*;
use crate::error_dynamics::ErrorDynamics;
use crate::interval::NamedBox;

/// Constant turn of the bicycle's reference model: a circle, known in closed form.
#[test]
fn reference_generator_matches_the_analytic_circle() {
    let sys = System::builtin("bicycle").unwrap();
    let (v, u2) = (1.5, 0.4);
    let w = v * u2 / 0.3;
    let refs = ReferenceInputs::new(vec![(1.2, vec![0.0, u2]), (0.8, vec![0.0, u2])]).unwrap();
    let th0: f64 = 0.3;
    let exact = |t: f64| {
        let th = th0 + w * t;
        [(v / w) * (th0.cos() - th.cos()), (v / w) * (th.sin() - th0.sin()), th, v]
    };
    let tr = simulate_reference(&sys, &[0.0, 0.0, th0, v], &refs, 1e-2).unwrap();
    assert!((tr.times.last().unwrap() - 2.0).abs() < 1e-12);
    for k in 0..tr.len() {
        let want = exact(tr.times[k]);
        for i in 0..4 {
            assert!((tr.ref_state(k)[i] - want[i]).abs() < 1e-8, "rk4 t={} {i}", tr.times[k]);
        }
    }
    // The closed loop with RK45 integrates the same reference.
    let mut fb = |_t: f64, _x: &[f64], _xr: &[f64], ur: &[f64], u: &mut [f64]| u.copy_from_slice(ur);
    let tr = simulate_closed_loop(
        &sys,
        &[0.0, 0.0, th0, v],
        &[0.0, 0.0, th0, v],
        &refs,
        &mut fb,
        &mut NoDisturbance,
        Integrator::rk45(1e-10, 1e-12),
    )
    .unwrap();
    assert!(tr.len() > 10 && tr.len() < 2000, "{} steps", tr.len());
    for k in 0..tr.len() {
        let want = exact(tr.times[k]);
        for i in 0..4 {
            assert!((tr.ref_state(k)[i] - want[i]).abs() < 1e-7, "rk45 t={} {i}", tr.times[k]);
            assert!((tr.state(k)[i] - want[i]).abs() < 1e-7);
        }
    }
}

#[test]
fn rk45_controls_the_error_and_inputs_are_clipped() {
    let sys = System::builtin("pendulum").unwrap();
    let refs = ReferenceInputs::new(vec![(3.0, vec![0.0])]).unwrap();
    // Feedback far beyond the limit: the applied input is clipped to ±1.15.
    let mut fb = |_t: f64, x: &[f64], _xr: &[f64], _ur: &[f64], u: &mut [f64]| u[0] = -100.0 * x[0];
    let mut run = |integ| {
        simulate_closed_loop(&sys, &[0.3, 0.0], &[0.0, 0.0], &refs, &mut fb, &mut NoDisturbance, integ).unwrap()
    };
    let fine = run(Integrator::Rk4 { dt: 1e-4 });
    let coarse = run(Integrator::rk45(1e-9, 1e-11));
    assert!(fine.inputs.iter().all(|u| u.abs() <= 1.15));
    assert!(fine.inputs.iter().any(|u| u.abs() == 1.15));
    let (a, b) = (fine.state(fine.len() - 1), coarse.state(coarse.len() - 1));
    // Clipping makes the right-hand side non-smooth; the adaptive step still resolves it.
    assert!((a[0] - b[0]).abs() < 1e-5 && (a[1] - b[1]).abs() < 1e-5, "{a:?} vs {b:?}");
    assert!(coarse.len() < fine.len() / 5);
    // Bad arguments are errors, not panics.
    assert!(simulate_closed_loop(
        &sys,
        &[0.3],
        &[0.0, 0.0],
        &refs,
        &mut fb,
        &mut NoDisturbance,
        Integrator::Rk4 { dt: 0.1 }
    )
    .is_err());
    assert!(simulate_closed_loop(
        &sys,
        &[0.3, 0.0],
        &[0.0, 0.0],
        &refs,
        &mut fb,
        &mut NoDisturbance,
        Integrator::Rk4 { dt: -1.0 }
    )
    .is_err());
    assert!(ReferenceInputs::new(vec![(f64::NAN, vec![0.0])]).is_err());
    assert!(ReferenceInputs::new(vec![(1.0, vec![0.0]), (1.0, vec![])]).is_err());
    assert_eq!(refs.at(5.0), &[0.0]);
}

/// `[x, x_r, E]` with `Ė = F(e(x, x_r), r, u, d, w)`: the polynomial error dynamics with the
/// implied remainders, each checked against its bounds at every evaluation.
struct Augmented<'a, K, D> {
    sys: &'a System,
    ed: &'a ErrorDynamics,
    fb: K,
    dist: D,
    u_r: Vec<f64>,
    max_fill: f64,
    max_error_excursion: f64,
}

impl<K: Feedback, D: Disturbance> OdeSystem for Augmented<'_, K, D> {
    fn dim(&self) -> usize {
        3 * self.sys.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.sys.n_states();
        let (x, rest) = y.split_at(n);
        let xr = &rest[..n];
        let mut u = vec![0.0; self.sys.n_inputs()];
        self.fb.input(t, x, xr, &self.u_r, &mut u);
        self.sys.clip_input(&mut u);
        let mut d = vec![0.0; self.sys.n_disturbances()];
        self.dist.disturbance(t, x, &mut d);
        let (dx, drest) = dy.split_at_mut(n);
        let (dxr, de) = drest.split_at_mut(n);
        self.sys.f(x, &u, &d, dx);
        self.sys.f_ref(xr, &self.u_r, dxr);
        let mut e = vec![0.0; n];
        self.sys.error(x, xr, &mut e);
        for (v, ei) in self.ed.error_vars.iter().zip(&e) {
            let b = self.ed.domain.get(v).unwrap();
            self.max_error_excursion = self.max_error_excursion.max(ei.abs() / b.mag());
        }
        let w = self.ed.implied_remainders(self.sys, &e, xr, &self.u_r, &u, &d).unwrap();
        for (wi, r) in w.iter().zip(&self.ed.remainders) {
            assert!(r.bounds.contains(*wi), "t = {t}: {} = {wi:e} outside {:?}", r.name, r.bounds);
            self.max_fill = self.max_fill.max(wi.abs() / r.bounds.mag());
        }
        let vals: Vec<f64> = e.iter().chain(xr).chain(&self.u_r).chain(&u).chain(&d).chain(&w).copied().collect();
        for i in 0..n {
            de[i] = self.ed.dynamics[i].eval(&vals).unwrap();
        }
    }
}

/// Simulates true system and reference; checks (1) e(t) from the exact error map equals
/// e(0) + ∫ F dt with the polynomial F and implied w (all w within bounds), and (2) the
/// central differences of the sampled e(t) match F along the run.
fn check_along_run<K: Feedback + Clone, D: Disturbance + Clone>(
    sys: &System,
    ed: &ErrorDynamics,
    x0: &[f64],
    xr0: &[f64],
    refs: &ReferenceInputs,
    fb: K,
    dist: D,
) {
    let n = sys.n_states();
    let mut e0 = vec![0.0; n];
    sys.error(x0, xr0, &mut e0);
    let mut aug =
        Augmented { sys, ed, fb: fb.clone(), dist: dist.clone(), u_r: vec![], max_fill: 0.0, max_error_excursion: 0.0 };
    let mut y = [x0, xr0, &e0].concat();
    let mut ws = Workspace::new(3 * n);
    let mut t0 = 0.0;
    let mut worst = 0.0f64;
    for (dur, ur) in refs.segments() {
        aug.u_r = ur.clone();
        let t1 = t0 + dur;
        let mut samples: Vec<(f64, Vec<f64>)> = vec![];
        integrate(&mut aug, Integrator::rk45(1e-11, 1e-13), t0, t1, &mut y, &mut ws, |t, yy| {
            samples.push((t, yy.to_vec()))
        })
        .unwrap();
        for (_, yy) in &samples {
            let mut e = vec![0.0; n];
            sys.error(&yy[..n], &yy[n..2 * n], &mut e);
            for i in 0..n {
                worst = worst.max((e[i] - yy[2 * n + i]).abs());
            }
        }
        t0 = t1;
    }
    assert!(worst < 1e-6, "integrated error dynamics drift from the error map by {worst:e}");
    assert!(aug.max_error_excursion <= 1.0, "the run left the tracking box ({})", aug.max_error_excursion);
    assert!(aug.max_fill > 0.01, "remainders were never exercised ({})", aug.max_fill);

    // (2) Finite differences of e(t) sampled from an RK4 run versus F at the samples.
    let (mut fb2, mut dist2) = (fb, dist);
    let dt = 1e-3;
    let tr = simulate_closed_loop(sys, x0, xr0, refs, &mut fb2, &mut dist2, Integrator::Rk4 { dt }).unwrap();
    let errs: Vec<Vec<f64>> = (0..tr.len())
        .map(|k| {
            let mut e = vec![0.0; n];
            sys.error(tr.state(k), tr.ref_state(k), &mut e);
            e
        })
        .collect();
    let mut switches = vec![];
    let mut acc = 0.0;
    for (d, _) in refs.segments() {
        acc += d;
        switches.push(acc);
    }
    let mut worst_fd = 0.0f64;
    let mut checked = 0;
    for k in 2..tr.len() - 2 {
        let t = tr.times[k];
        if switches.iter().any(|s| (t - s).abs() < 3.0 * dt) {
            continue;
        }
        let w = ed
            .implied_remainders(sys, &errs[k], tr.ref_state(k), tr.ref_input(k), tr.input(k), tr.disturbance(k))
            .unwrap();
        let vals: Vec<f64> = errs[k]
            .iter()
            .chain(tr.ref_state(k))
            .chain(tr.ref_input(k))
            .chain(tr.input(k))
            .chain(tr.disturbance(k))
            .chain(&w)
            .copied()
            .collect();
        for i in 0..n {
            // Fourth-order central difference.
            let fd = (-errs[k + 2][i] + 8.0 * errs[k + 1][i] - 8.0 * errs[k - 1][i] + errs[k - 2][i]) / (12.0 * dt);
            let f = ed.dynamics[i].eval(&vals).unwrap();
            worst_fd = worst_fd.max((fd - f).abs());
        }
        checked += 1;
    }
    assert!(checked > 1000);
    assert!(worst_fd < 1e-6, "finite differences of e(t) differ from F by {worst_fd:e}");
}

#[test]
fn pendulum_error_dynamics_match_a_simulated_run() {
    let sys = System::builtin("pendulum").unwrap();
    let dom = NamedBox::of(&[
        ("theta", -0.2, 0.2),
        ("omega", -0.2, 0.2),
        ("theta_r", -0.5, 0.5),
        ("omega_r", -1.0, 1.0),
        ("u_r", -1.0, 1.0),
    ])
    .unwrap();
    let ed = ErrorDynamics::build(&sys, &dom, 3).unwrap();
    let refs = ReferenceInputs::new(vec![(1.0, vec![0.5]), (1.5, vec![-0.6]), (1.5, vec![0.3])]).unwrap();
    // Smooth feedback: cancel the reference's sin, then PD on the error.
    let fb = |_t: f64, x: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]| {
        u[0] = ur[0] - xr[0].sin() - 2.0 * (x[0] - xr[0]) - 2.0 * (x[1] - xr[1]);
    };
    check_along_run(&sys, &ed, &[0.2, -0.05], &[0.1, 0.0], &refs, fb, NoDisturbance);
}

#[test]
fn bicycle_error_dynamics_match_a_simulated_run() {
    let sys = System::builtin("bicycle").unwrap();
    let dom = crate::test_support::bicycle_domain();
    let ed = ErrorDynamics::build(&sys, &dom, 3).unwrap();
    let refs =
        ReferenceInputs::new(vec![(1.0, vec![0.5, 0.4]), (1.5, vec![-0.5, -0.5]), (1.5, vec![0.0, 0.6])]).unwrap();
    let s2 = sys.clone();
    let fb = move |_t: f64, x: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]| {
        let mut e = [0.0; 4];
        s2.error(x, xr, &mut e);
        u[0] = ur[0] - 1.0 * e[0] - 2.0 * e[3];
        u[1] = ur[1] - 0.5 * e[1] - 1.0 * e[2];
    };
    let dist = |t: f64, _x: &[f64], d: &mut [f64]| d[0] = 0.05 * (3.0 * t).sin();
    check_along_run(&sys, &ed, &[0.05, -0.05, 0.35, 1.6], &[0.0, 0.0, 0.3, 1.5], &refs, fb, dist);
}
