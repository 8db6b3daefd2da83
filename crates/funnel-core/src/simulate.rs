//! Simulation: fixed-step RK4 and adaptive Dormand–Prince RK45 integrators, the true system in
//! closed loop with a feedback law (inputs clipped to `U`) and a disturbance signal, and a
//! reference generator from piecewise-constant reference inputs.
//!
//! The closed loop integrates the true state and the reference state together,
//! `d/dt (x, x_r) = (f(x, sat_U(k(t, x, x_r, u_r)), d(t, x)), f_r(x_r, u_r))`, one reference
//! segment at a time (so no step straddles a jump of `u_r`). Integration loops allocate
//! nothing per step; trajectories are stored flat.

// Index loops over stages and components mirror the Butcher tableau; iterator forms obscure it.
#![allow(clippy::needless_range_loop)]

use crate::error::{CoreError, Result};
use crate::system::System;

/// A right-hand side `ẏ = g(t, y)` for the integrators.
pub trait OdeSystem {
    /// Dimension of `y`.
    fn dim(&self) -> usize;
    /// Writes `g(t, y)` into `dy`.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
}

/// A feedback law `u = k(t, x, x_r, u_r)` (written into `u`; clipping is applied afterwards).
pub trait Feedback {
    /// Computes the input.
    fn input(&mut self, t: f64, x: &[f64], x_r: &[f64], u_r: &[f64], u: &mut [f64]);
}

impl<F: FnMut(f64, &[f64], &[f64], &[f64], &mut [f64])> Feedback for F {
    fn input(&mut self, t: f64, x: &[f64], x_r: &[f64], u_r: &[f64], u: &mut [f64]) {
        self(t, x, x_r, u_r, u)
    }
}

/// A disturbance signal `d(t, x)`.
pub trait Disturbance {
    /// Computes the disturbance.
    fn disturbance(&mut self, t: f64, x: &[f64], d: &mut [f64]);
}

impl<F: FnMut(f64, &[f64], &mut [f64])> Disturbance for F {
    fn disturbance(&mut self, t: f64, x: &[f64], d: &mut [f64]) {
        self(t, x, d)
    }
}

/// No disturbance: `d = 0`.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDisturbance;

impl Disturbance for NoDisturbance {
    fn disturbance(&mut self, _t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
    }
}

/// Integrator choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta with step `dt` (the last step of a segment is
    /// shortened to land on its end).
    Rk4 {
        /// Step size.
        dt: f64,
    },
    /// Dormand–Prince 5(4) with error control `|err_i| ≤ atol + rtol·max(|y_i|, |y_new,i|)`
    /// (RMS norm), step bounds `h_max` and an initial step `h0`.
    Rk45 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Initial step.
        h0: f64,
        /// Largest step.
        h_max: f64,
    },
}

impl Integrator {
    /// RK45 with the given tolerances, `h0 = 1e-3`, `h_max = 0.1`.
    pub fn rk45(rtol: f64, atol: f64) -> Self {
        Integrator::Rk45 { rtol, atol, h0: 1e-3, h_max: 0.1 }
    }

    fn check(&self) -> Result<()> {
        let bad = |what: &str, v: f64| {
            Err(CoreError::Domain(format!("integrator {what} must be positive and finite, got {v}")))
        };
        match *self {
            Integrator::Rk4 { dt } if !(dt > 0.0 && dt.is_finite()) => bad("step dt", dt),
            Integrator::Rk45 { rtol, atol, h0, h_max } => {
                for (w, v) in [("rtol", rtol), ("atol", atol), ("h0", h0), ("h_max", h_max)] {
                    if !(v > 0.0 && v.is_finite()) {
                        return bad(w, v);
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Work buffers for the integrators (allocated once).
#[derive(Clone, Debug)]
pub struct Workspace {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    y5: Vec<f64>,
}

impl Workspace {
    /// Buffers for dimension `n`.
    pub fn new(n: usize) -> Self {
        Self { k: std::array::from_fn(|_| vec![0.0; n]), tmp: vec![0.0; n], y5: vec![0.0; n] }
    }
}

/// One RK4 step of size `h` from `(t, y)`, in place.
pub fn rk4_step(sys: &mut impl OdeSystem, t: f64, y: &mut [f64], h: f64, ws: &mut Workspace) {
    let n = y.len();
    let [k1, k2, k3, k4, ..] = &mut ws.k;
    let tmp = &mut ws.tmp;
    sys.rhs(t, y, k1);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k1[i];
    }
    sys.rhs(t + 0.5 * h, tmp, k2);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k2[i];
    }
    sys.rhs(t + 0.5 * h, tmp, k3);
    for i in 0..n {
        tmp[i] = y[i] + h * k3[i];
    }
    sys.rhs(t + h, tmp, k4);
    for i in 0..n {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Integrates `y` from `t0` to `t1` with `integrator`, calling `observe(t, y)` after every
/// accepted step (not at `t0`). Returns the number of accepted steps. Fails if RK45's step
/// underflows or the state becomes non-finite.
pub fn integrate(
    sys: &mut impl OdeSystem,
    integrator: Integrator,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    ws: &mut Workspace,
    mut observe: impl FnMut(f64, &[f64]),
) -> Result<usize> {
    integrator.check()?;
    let mut t = t0;
    let mut steps = 0;
    match integrator {
        Integrator::Rk4 { dt } => {
            let n_steps = ((t1 - t0) / dt - 1e-9).ceil().max(0.0) as usize;
            for k in 0..n_steps {
                let next = if k + 1 == n_steps { t1 } else { t0 + (k + 1) as f64 * dt };
                rk4_step(sys, t, y, next - t, ws);
                t = next;
                steps += 1;
                if y.iter().any(|v| !v.is_finite()) {
                    return Err(CoreError::Domain(format!("simulation diverged at t = {t}")));
                }
                observe(t, y);
            }
        }
        Integrator::Rk45 { rtol, atol, h0, h_max } => {
            let mut h = h0.min(t1 - t0);
            let mut fsal = false;
            while t < t1 - 1e-12 * (1.0 + t1.abs()) {
                h = h.min(t1 - t).min(h_max);
                if h < 1e-12 * (1.0 + t.abs()) {
                    return Err(CoreError::Domain(format!("RK45 step size underflow at t = {t}")));
                }
                let err = dopri_step(sys, t, y, h, ws, fsal, (rtol, atol));
                if err <= 1.0 {
                    t += h;
                    y.copy_from_slice(&ws.y5);
                    // First-same-as-last: k7 is the derivative at the new point.
                    let [k1, .., k7] = &mut ws.k;
                    k1.copy_from_slice(k7);
                    fsal = true;
                    steps += 1;
                    if y.iter().any(|v| !v.is_finite()) {
                        return Err(CoreError::Domain(format!("simulation diverged at t = {t}")));
                    }
                    observe(t, y);
                }
                let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
                h *= factor;
            }
        }
    }
    Ok(steps)
}

/// One Dormand–Prince step; the 5th-order result goes to `ws.y5`, returns the scaled error norm.
fn dopri_step(
    sys: &mut impl OdeSystem,
    t: f64,
    y: &[f64],
    h: f64,
    ws: &mut Workspace,
    fsal: bool,
    (rtol, atol): (f64, f64),
) -> f64 {
    const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
        [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
        [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
    ];
    const E: [f64; 7] =
        [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
    let n = y.len();
    if !fsal {
        sys.rhs(t, y, &mut ws.k[0]);
    }
    for s in 1..7 {
        for i in 0..n {
            let mut acc = y[i];
            for j in 0..s {
                acc += h * A[s][j] * ws.k[j][i];
            }
            ws.tmp[i] = acc;
        }
        let (_, rest) = ws.k.split_at_mut(s);
        sys.rhs(t + C[s] * h, &ws.tmp, &mut rest[0]);
    }
    // Row 6 of A is the 5th-order solution: tmp holds it after stage 7's argument.
    ws.y5.copy_from_slice(&ws.tmp);
    let mut sum = 0.0;
    for i in 0..n {
        let mut e = 0.0;
        for j in 0..7 {
            e += E[j] * ws.k[j][i];
        }
        let sc = atol + rtol * y[i].abs().max(ws.y5[i].abs());
        sum += (h * e / sc).powi(2);
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Piecewise-constant reference inputs: a list of `(duration, u_r)` segments.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceInputs {
    segments: Vec<(f64, Vec<f64>)>,
}

impl ReferenceInputs {
    /// Checks durations (positive, finite) and values (finite, equal lengths).
    pub fn new(segments: Vec<(f64, Vec<f64>)>) -> Result<Self> {
        let m = segments.first().map_or(0, |s| s.1.len());
        for (k, (dur, u)) in segments.iter().enumerate() {
            if !(*dur > 0.0 && dur.is_finite()) {
                return Err(CoreError::Domain(format!(
                    "reference segment {k}: duration {dur} must be positive and finite"
                )));
            }
            if u.len() != m {
                return Err(CoreError::Domain(format!(
                    "reference segment {k} has {} inputs, segment 0 has {m}",
                    u.len()
                )));
            }
            for v in u {
                crate::error::ensure_finite(format!("reference input of segment {k}"), *v)?;
            }
        }
        Ok(Self { segments })
    }

    /// The segments.
    pub fn segments(&self) -> &[(f64, Vec<f64>)] {
        &self.segments
    }

    /// Total duration.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.0).sum()
    }

    /// `u_r(t)` (right-continuous; the last value after the end; empty before any segment).
    pub fn at(&self, t: f64) -> &[f64] {
        let mut acc = 0.0;
        for (d, u) in &self.segments {
            acc += d;
            if t < acc {
                return u;
            }
        }
        self.segments.last().map_or(&[], |s| &s.1)
    }
}

/// A simulated run, stored flat: sample `k` is at `times[k]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Sample times (the initial time first).
    pub times: Vec<f64>,
    /// True states, `n_states` per sample (empty for a reference-only run).
    pub states: Vec<f64>,
    /// Reference states, `n_states` per sample.
    pub ref_states: Vec<f64>,
    /// Applied (clipped) inputs, `n_inputs` per sample.
    pub inputs: Vec<f64>,
    /// Reference inputs, `n_ref_inputs` per sample.
    pub ref_inputs: Vec<f64>,
    /// Disturbances, `n_disturbances` per sample.
    pub disturbances: Vec<f64>,
    /// Dimensions `(n_states, n_inputs, n_ref_inputs, n_disturbances)`.
    pub dims: (usize, usize, usize, usize),
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// True state at sample `k`.
    pub fn state(&self, k: usize) -> &[f64] {
        let n = self.dims.0;
        &self.states[k * n..(k + 1) * n]
    }

    /// Reference state at sample `k`.
    pub fn ref_state(&self, k: usize) -> &[f64] {
        let n = self.dims.0;
        &self.ref_states[k * n..(k + 1) * n]
    }

    /// Applied input at sample `k`.
    pub fn input(&self, k: usize) -> &[f64] {
        let m = self.dims.1;
        &self.inputs[k * m..(k + 1) * m]
    }

    /// Reference input at sample `k` (the one in force from `times[k]` on).
    pub fn ref_input(&self, k: usize) -> &[f64] {
        let m = self.dims.2;
        &self.ref_inputs[k * m..(k + 1) * m]
    }

    /// Disturbance at sample `k`.
    pub fn disturbance(&self, k: usize) -> &[f64] {
        let m = self.dims.3;
        &self.disturbances[k * m..(k + 1) * m]
    }
}

/// The closed loop on `(x, x_r)` for one reference segment.
struct ClosedLoop<'a, K, D> {
    system: &'a System,
    feedback: &'a mut K,
    disturbance: &'a mut D,
    u_r: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
}

impl<K: Feedback, D: Disturbance> ClosedLoop<'_, K, D> {
    /// Evaluates the clipped input and the disturbance at `(t, x, x_r)` into `self.u`, `self.d`.
    fn signals(&mut self, t: f64, x: &[f64], xr: &[f64]) {
        self.feedback.input(t, x, xr, &self.u_r, &mut self.u);
        self.system.clip_input(&mut self.u);
        self.disturbance.disturbance(t, x, &mut self.d);
    }
}

impl<K: Feedback, D: Disturbance> OdeSystem for ClosedLoop<'_, K, D> {
    fn dim(&self) -> usize {
        2 * self.system.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.system.n_states();
        let (x, xr) = y.split_at(n);
        self.signals(t, x, xr);
        let (dx, dxr) = dy.split_at_mut(n);
        self.system.f(x, &self.u, &self.d, dx);
        self.system.f_ref(xr, &self.u_r, dxr);
    }
}

/// The reference model `ẋ_r = f_r(x_r, u_r)` under the held input `u_r`, as an ODE for the
/// integrators.
#[derive(Clone, Debug)]
pub struct ReferenceOde<'a> {
    /// The system whose reference model it is.
    pub system: &'a System,
    /// The held reference input.
    pub u_r: Vec<f64>,
}

impl OdeSystem for ReferenceOde<'_> {
    fn dim(&self) -> usize {
        self.system.n_states()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.system.f_ref(y, &self.u_r, dy);
    }
}

fn check_len(what: &str, got: usize, want: usize) -> Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(CoreError::Domain(format!("{what} has {got} entries, expected {want}")))
    }
}

/// Simulates the true system from `x0` in closed loop with `feedback` (clipped to `U`) under
/// `disturbance`, tracking the reference generated from `x_r0` by `reference`, over the
/// reference's whole duration. Samples are recorded at `t = 0` and after every accepted step.
pub fn simulate_closed_loop<K: Feedback, D: Disturbance>(
    system: &System,
    x0: &[f64],
    x_r0: &[f64],
    reference: &ReferenceInputs,
    feedback: &mut K,
    disturbance: &mut D,
    integrator: Integrator,
) -> Result<Trajectory> {
    let n = system.n_states();
    check_len("initial state", x0.len(), n)?;
    check_len("initial reference state", x_r0.len(), n)?;
    let mr = system.reference.inputs.len();
    for (k, (_, u)) in reference.segments().iter().enumerate() {
        check_len(&format!("reference input of segment {k}"), u.len(), mr)?;
    }
    let mut cl = ClosedLoop {
        system,
        feedback,
        disturbance,
        u_r: reference.segments().first().map_or(vec![0.0; mr], |s| s.1.clone()),
        u: vec![0.0; system.n_inputs()],
        d: vec![0.0; system.n_disturbances()],
    };
    let mut traj = Trajectory { dims: (n, system.n_inputs(), mr, system.n_disturbances()), ..Default::default() };
    let mut y = [x0, x_r0].concat();
    let mut ws = Workspace::new(2 * n);
    let record = |cl: &mut ClosedLoop<K, D>, traj: &mut Trajectory, t: f64, y: &[f64]| {
        let (x, xr) = y.split_at(n);
        cl.signals(t, x, xr);
        traj.times.push(t);
        traj.states.extend_from_slice(x);
        traj.ref_states.extend_from_slice(xr);
        traj.inputs.extend_from_slice(&cl.u);
        traj.ref_inputs.extend_from_slice(&cl.u_r);
        traj.disturbances.extend_from_slice(&cl.d);
    };
    record(&mut cl, &mut traj, 0.0, &y);
    let mut t0 = 0.0;
    let segments = reference.segments().to_vec();
    for (k, (dur, u_r)) in segments.iter().enumerate() {
        cl.u_r.copy_from_slice(u_r);
        let t1 = t0 + dur;
        // `cl` is the ODE while integrating: collect the states, then evaluate the signals.
        let mut ts: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        integrate(&mut cl, integrator, t0, t1, &mut y, &mut ws, |t, yy| {
            ts.push(t);
            ys.extend_from_slice(yy);
        })?;
        // At a switch the recorded sample carries the next segment's u_r.
        let next_ur = segments.get(k + 1).map(|s| s.1.clone());
        for (j, &t) in ts.iter().enumerate() {
            let yy = &ys[j * 2 * n..(j + 1) * 2 * n];
            if j + 1 == ts.len() {
                if let Some(u) = &next_ur {
                    cl.u_r.copy_from_slice(u);
                }
            }
            record(&mut cl, &mut traj, t, yy);
        }
        t0 = t1;
    }
    Ok(traj)
}

/// Integrates the reference model alone from `x_r0` under `reference` (RK4 with step `dt`,
/// landing exactly on segment ends). Only `times`, `ref_states` and `ref_inputs` are filled.
pub fn simulate_reference(system: &System, x_r0: &[f64], reference: &ReferenceInputs, dt: f64) -> Result<Trajectory> {
    let n = system.n_states();
    check_len("initial reference state", x_r0.len(), n)?;
    let mr = system.reference.inputs.len();
    let mut sys = ReferenceOde { system, u_r: vec![0.0; mr] };
    let mut traj = Trajectory { dims: (n, 0, mr, 0), ..Default::default() };
    let mut y = x_r0.to_vec();
    let mut ws = Workspace::new(n);
    traj.times.push(0.0);
    traj.ref_states.extend_from_slice(&y);
    traj.ref_inputs.extend_from_slice(reference.segments().first().map_or(&[][..], |s| &s.1));
    let mut t0 = 0.0;
    let segs = reference.segments();
    for (k, (dur, u_r)) in segs.iter().enumerate() {
        check_len(&format!("reference input of segment {k}"), u_r.len(), mr)?;
        sys.u_r.copy_from_slice(u_r);
        let next = segs.get(k + 1).map_or(u_r, |s| &s.1);
        let (times, states, inputs) = (&mut traj.times, &mut traj.ref_states, &mut traj.ref_inputs);
        let t1 = t0 + dur;
        integrate(&mut sys, Integrator::Rk4 { dt }, t0, t1, &mut y, &mut ws, |t, yy| {
            times.push(t);
            states.extend_from_slice(yy);
            inputs.extend_from_slice(if (t - t1).abs() < 1e-12 { next } else { u_r });
        })?;
        t0 = t1;
    }
    Ok(traj)
}

#[cfg(test)]
mod tests;
