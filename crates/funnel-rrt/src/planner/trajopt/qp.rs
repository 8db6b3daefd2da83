//! The QP of one schedule (generator sequence + switch steps + obstacle sides), assembled in
//! Clarabel's form `min ½ zᵀPz + qᵀz  s.t.  Az + s = b, s ∈ {0}^{n_eq} × ℝ₊^{n_in}`.
//!
//! Variables `z = (x_0, …, x_N, u_0, …, u_{N−1})`. Every inequality is written `g·z ≤ h`, so its
//! row of `A` is `g` and its entry of `b` is `h`.

use super::dwell::DwellBox;
use super::{Side, TrajoptProblem};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// The rows of the QP as triplets, equalities first.
pub(crate) struct QpRows {
    rows_i: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
    n_eq: usize,
}

impl QpRows {
    fn new() -> Self {
        Self { rows_i: Vec::new(), cols: Vec::new(), vals: Vec::new(), b: Vec::new(), n_eq: 0 }
    }

    fn push(&mut self, terms: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(c, v) in terms {
            if v != 0.0 {
                self.rows_i.push(r);
                self.cols.push(c);
                self.vals.push(v);
            }
        }
        self.b.push(rhs);
    }

    /// `g·z = h`.
    fn eq(&mut self, terms: &[(usize, f64)], rhs: f64) {
        debug_assert_eq!(self.n_eq, self.b.len(), "equalities come first");
        self.push(terms, rhs);
        self.n_eq += 1;
    }

    /// `g·z ≤ h`; an infinite `h` (an unrestricted bound) adds nothing.
    fn le(&mut self, terms: &[(usize, f64)], rhs: f64) {
        if rhs.is_finite() {
            self.push(terms, rhs);
        }
    }
}

/// What the solver returned.
pub(crate) struct QpResult {
    pub status: SolverStatus,
    pub z: Vec<f64>,
    pub cost: f64,
    pub solve_time: f64,
}

/// Assembles and solves the QP of a schedule: `gen_of_step[k]` is the generator of step `k`,
/// `sides[j]` the side of obstacle `j` (for the obstacles the problem keeps), `dwell` the boxes
/// the reference must stay in before the joints ([`super::dwell`]).
pub(crate) fn solve(p: &TrajoptProblem, gen_of_step: &[usize], sides: &[Side], dwell: &[DwellBox]) -> QpResult {
    let (n, m, big_n) = (p.model.n(), p.model.m(), p.n_steps);
    let xi = |k: usize, i: usize| k * n + i;
    let ui = |k: usize, j: usize| n * (big_n + 1) + k * m + j;
    let nz = n * (big_n + 1) + m * big_n;
    let eps = p.constraint_margin;
    let mut rows = QpRows::new();
    // x_0 = start.
    for i in 0..n {
        rows.eq(&[(xi(0, i), 1.0)], p.start[i]);
    }
    // x_{k+1} − Φ x_k − Γ u_k = 0.
    let (phi, gamma) = (&p.disc.phi, &p.disc.gamma);
    let mut terms = Vec::with_capacity(2 * n + m);
    for k in 0..big_n {
        for i in 0..n {
            terms.clear();
            terms.push((xi(k + 1, i), 1.0));
            terms.extend((0..n).map(|j| (xi(k, j), -phi[(i, j)])));
            terms.extend((0..m).map(|j| (ui(k, j), -gamma[(i, j)])));
            rows.eq(&terms, 0.0);
        }
    }
    // Regions: the inputs of step k in its generator's bounds; sample k's state in the
    // (inter-sample-tightened) bounds of every generator it touches.
    for (k, &g) in gen_of_step.iter().enumerate() {
        let lim = &p.limits[g];
        for j in 0..m {
            rows.le(&[(ui(k, j), 1.0)], lim.input_hi[j] - eps);
            rows.le(&[(ui(k, j), -1.0)], -(lim.input_lo[j] + eps));
        }
    }
    for k in 0..=big_n {
        for g in p.gens_at(gen_of_step, k) {
            let lim = &p.limits[g];
            for i in 0..n {
                let mg = lim.between_samples[i];
                rows.le(&[(xi(k, i), 1.0)], lim.state_hi[i] - mg - eps);
                rows.le(&[(xi(k, i), -1.0)], -(lim.state_lo[i] + mg + eps));
            }
        }
    }
    // Dwell windows: the samples (tightened by the between-samples margin, so the reference
    // stays in the box between them) and the held inputs.
    for d in dwell {
        let lim = &p.limits[d.generator];
        for k in d.k0..=d.k1 {
            for i in (0..n).filter(|&i| d.state_lo[i].is_finite() || d.state_hi[i].is_finite()) {
                let mg = lim.chord[i];
                rows.le(&[(xi(k, i), 1.0)], d.state_hi[i] - mg - eps);
                rows.le(&[(xi(k, i), -1.0)], -(d.state_lo[i] + mg + eps));
            }
        }
        for k in d.k0..d.k1 {
            for j in 0..m {
                rows.le(&[(ui(k, j), 1.0)], d.input_hi[j] - eps);
                rows.le(&[(ui(k, j), -1.0)], -(d.input_lo[j] + eps));
            }
        }
    }
    // The funnel interval of the plane's state, grown by the swept margin, inside the
    // workspace at every sample and on its side of every obstacle present near it.
    let c = p.coord;
    let ws = p.scene.workspace;
    for k in 0..=big_n {
        let pad = p.padding(gen_of_step, k);
        rows.le(&[(xi(k, c), -1.0)], -(ws[1] - pad.lo + pad.delta + eps));
        rows.le(&[(xi(k, c), 1.0)], ws[3] - pad.hi - pad.delta - eps);
        for (o, side) in p.obstacles.iter().zip(sides) {
            if !o.active_near(p.time(k), 0.5 * p.h) {
                continue;
            }
            match side {
                Side::Above => rows.le(&[(xi(k, c), -1.0)], -(o.hi - pad.lo + pad.delta + eps)),
                Side::Below => rows.le(&[(xi(k, c), 1.0)], o.lo - pad.hi - pad.delta - eps),
            }
        }
    }
    // The final funnel interval inside the goal (at a sample: no swept margin).
    let pad = p.padding(gen_of_step, big_n);
    rows.le(&[(xi(big_n, c), -1.0)], -(p.goal[0] - pad.lo + eps));
    rows.le(&[(xi(big_n, c), 1.0)], p.goal[1] - pad.hi - eps);

    // Objective h Σ_k |u_k|²: ½ zᵀPz with P = 2h I on the inputs (upper triangle: diagonal).
    let pi: Vec<usize> = (0..m * big_n).map(|k| n * (big_n + 1) + k).collect();
    let pm = CscMatrix::new_from_triplets(nz, nz, pi.clone(), pi, vec![2.0 * p.h; m * big_n]);
    let q = vec![0.0; nz];
    let n_rows = rows.b.len();
    let a = CscMatrix::new_from_triplets(n_rows, nz, rows.rows_i, rows.cols, rows.vals);
    let cones = [SupportedConeT::ZeroConeT(rows.n_eq), SupportedConeT::NonnegativeConeT(n_rows - rows.n_eq)];
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    match DefaultSolver::new(&pm, &q, &a, &rows.b, &cones, settings) {
        Ok(mut solver) => {
            solver.solve();
            let s = &solver.solution;
            QpResult { status: s.status, z: s.x.clone(), cost: s.obj_val, solve_time: s.solve_time }
        }
        Err(_) => QpResult { status: SolverStatus::NumericalError, z: vec![], cost: f64::NAN, solve_time: 0.0 },
    }
}
