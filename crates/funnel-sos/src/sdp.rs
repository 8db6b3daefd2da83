//! Assembly of an [`SosProgram`] into Clarabel's conic form and the solver state.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. The program is put in image
//! form: the decision variables `x` are the free scalars, the free polynomials' coefficients
//! and the upper triangles of the Gram matrices; the rows are, in this order,
//!
//! | cone | rows | content |
//! |---|---|---|
//! | `ZeroConeT` | one per monomial `α` of each SOS constraint | `p_α(x, θ) − Σ_{m_i m_j = α} w_ij Q_ij = 0` (`w = 1` on the diagonal, `2` off it) |
//! | | one per monomial of each equality, one per scalar equality | `e(x, θ) = 0` |
//! | `NonnegativeConeT` | scalar inequalities, 1×1 Gram blocks | `s = e(x, θ) ≥ 0`, `s = Q_00` |
//! | `SecondOrderConeT(3)` | one per 2×2 Gram block | `s = (a + c, 2b, a − c)`, i.e. `[a b; b c] ⪰ 0 ⇔ ‖(2b, a − c)‖ ≤ a + c` |
//! | `PSDTriangleConeT(n)` | one per Gram block of order `n ≥ 3` | `s = svec(Q)`: rows `−x_{Q_ij}·(1 or √2) + s = 0` |
//!
//! Clarabel's `svec` stacks the upper triangle column by column, `(0,0), (0,1), (1,1),
//! (0,2), …` — entry `(i, j), i ≤ j` at index `j(j+1)/2 + i` — with off-diagonals scaled by
//! `√2` (see `svec_to_mat` in clarabel's `algebra/dense/matrix_math.rs`); the Gram variables
//! are stored in the same order, so the PSD rows are a scaled identity.
//!
//! `A` is stored sparse, built from triplets sorted by column and row with duplicates summed
//! and zeros dropped (Clarabel's chordal decomposition and its sparsity analysis are defeated
//! by stored zeros). Entries may depend on parameters: the *pattern* (which triplets exist)
//! is compiled once in [`SosSolver::new`]; each solve only evaluates the numbers.

use crate::certificate::{check, Certificate};
use crate::compiled::{Compiled, Layout, Origin};
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Param};
use crate::program::{display_mono, ParameterPolynomial, ScalarKind, Sense, SosProgram};
use crate::settings::SosSettings;
use crate::solution::{ProblemSize, SolveInfo, SolveStatus, SosSolution};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use funnel_core::Polynomial;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The solver state: a compiled program, the current parameter values and the settings.
/// Change parameters with [`SosSolver::set_parameter`] and call [`SosSolver::solve`] again;
/// the symbolic structure is not rebuilt.
#[derive(Debug, Clone)]
pub struct SosSolver {
    compiled: Arc<Compiled>,
    theta: Vec<f64>,
    settings: SosSettings,
}

struct Builder {
    trip: Vec<(usize, u32, u32, f64)>,
    b: Vec<(usize, u32, f64)>,
    intern: HashMap<Vec<u32>, u32>,
    pmonos: Vec<Vec<u32>>,
    row: usize,
}

impl Builder {
    fn pm(&mut self, m: &[u32]) -> u32 {
        if m.is_empty() {
            return 0;
        }
        if let Some(&k) = self.intern.get(m) {
            return k;
        }
        let k = self.pmonos.len() as u32;
        self.pmonos.push(m.to_vec());
        self.intern.insert(m.to_vec(), k);
        k
    }
    /// Adds `sign · e(x)` to row `r` in the `Ax + s = b` convention: variable terms go to `A`
    /// with `sign`, the constant to `b` with `−sign`.
    fn expr(&mut self, r: usize, e: &AffineExpr, sign: f64) {
        for (k, c) in e.terms() {
            let pm = self.pm(&k.params);
            match k.var {
                Some(v) => self.trip.push((r, v, pm, sign * c)),
                None => self.b.push((r, pm, -sign * c)),
            }
        }
    }
    fn next(&mut self) -> usize {
        self.row += 1;
        self.row - 1
    }
}

impl Compiled {
    fn new(program: &SosProgram) -> Result<Compiled> {
        let t0 = Instant::now();
        let program = program.clone();
        let has_constraints = !program.sos_records().is_empty()
            || !program.equality_records().is_empty()
            || !program.scalar_records().is_empty()
            || !program.grams().is_empty();
        if !has_constraints {
            return Err(SosError::Malformed(
                "empty program: add an SOS, equality or scalar constraint before solving".into(),
            ));
        }
        if program.var_records().is_empty() {
            return Err(SosError::Malformed(
                "the program has no decision variables: nothing to solve — for a fixed \
                 polynomial use add_sos, which creates its Gram matrix, or add a variable"
                    .into(),
            ));
        }
        let mut bld =
            Builder { trip: Vec::new(), b: Vec::new(), intern: HashMap::new(), pmonos: vec![Vec::new()], row: 0 };
        let mut origins = Vec::new();
        // Zero cone: coefficient matching.
        for s in program.sos_records() {
            let mut row_of: HashMap<Vec<u32>, usize> = HashMap::new();
            for (m, e) in s.poly.terms() {
                let r = bld.next();
                row_of.insert(m.exponents().to_vec(), r);
                origins.push(Origin {
                    what: format!("coefficient of {} in `{}`", display_mono(m, s.poly.vars()), s.name),
                });
                bld.expr(r, e, 1.0);
            }
            for &g in &s.grams {
                let gram = &program.gram(g);
                let n = gram.order();
                let mut row = |a: Vec<u32>, bld: &mut Builder| match row_of.get(&a) {
                    Some(&r) => r,
                    None => {
                        let r = bld.next();
                        origins.push(Origin {
                            what: format!(
                                "coefficient of {} in `{}`",
                                display_mono(&funnel_core::Monomial::new(a.clone()), &gram.vars),
                                s.name
                            ),
                        });
                        row_of.insert(a, r);
                        r
                    }
                };
                match &gram.face {
                    None => {
                        for j in 0..n {
                            for i in 0..=j {
                                let r = row(gram.basis[i].mul(&gram.basis[j]).into_exponents(), &mut bld);
                                let w = if i == j { 1.0 } else { 2.0 };
                                bld.trip.push((r, gram.var(i, j), 0, -w));
                            }
                        }
                    }
                    // A reduced basis: Q′_ij contributes w_ij·b_i b_j, a polynomial.
                    Some(face) => {
                        for j in 0..n {
                            for i in 0..=j {
                                for (a, c) in &face.products_f64[crate::program::upper_index(i, j)] {
                                    let r = row(a.clone(), &mut bld);
                                    bld.trip.push((r, gram.var(i, j), 0, -c));
                                }
                            }
                        }
                    }
                }
            }
        }
        // The variable slots a reduced Gram does not use: fixed to zero.
        for gram in program.grams() {
            for v in gram.unused_slots() {
                let r = bld.next();
                origins.push(Origin { what: format!("unused slot x{v} of the reduced Gram `{}`", gram.name) });
                bld.trip.push((r, v, 0, 1.0));
            }
        }
        for e in program.equality_records() {
            for (m, c) in e.diff.terms() {
                let r = bld.next();
                origins.push(Origin {
                    what: format!("coefficient of {} in `{}`", display_mono(m, e.diff.vars()), e.name),
                });
                bld.expr(r, c, 1.0);
            }
        }
        for s in program.scalar_records().iter().filter(|s| s.kind == ScalarKind::Zero) {
            let r = bld.next();
            origins.push(Origin { what: format!("scalar equality `{}`", s.name) });
            bld.expr(r, &s.expr, 1.0);
        }
        let nzero = bld.row;
        // Nonnegative cone.
        for s in program.scalar_records().iter().filter(|s| s.kind == ScalarKind::Nonneg) {
            let r = bld.next();
            bld.expr(r, &s.expr, -1.0);
        }
        let margin = program.gram_margin_record().map(|(m, scope)| (m.index() as u32, scope));
        let mut layout = vec![Layout::Empty; program.grams().len()];
        for (g, gram) in program.grams().iter().enumerate() {
            if gram.order() == 1 {
                let r = bld.next();
                bld.trip.push((r, gram.var(0, 0), 0, -1.0));
                if let Some((m, _)) = margin.filter(|(_, scope)| scope.lifts(gram.origin)) {
                    bld.trip.push((r, m, 0, 1.0));
                }
                layout[g] = Layout::Nonneg(r);
            }
        }
        let nnonneg = bld.row - nzero;
        // Second-order cones for 2×2 blocks: s = (a + c, 2b, a − c).
        let mut nsoc = 0;
        for (g, gram) in program.grams().iter().enumerate() {
            if gram.order() == 2 {
                let r = bld.row;
                bld.row += 3;
                let (a, b, c) = (gram.var(0, 0), gram.var(0, 1), gram.var(1, 1));
                bld.trip.push((r, a, 0, -1.0));
                bld.trip.push((r, c, 0, -1.0));
                bld.trip.push((r + 1, b, 0, -2.0));
                bld.trip.push((r + 2, a, 0, -1.0));
                bld.trip.push((r + 2, c, 0, 1.0));
                // Q − mI ⪰ 0: (a − m) + (c − m) ≥ ‖(2b, a − c)‖.
                if let Some((m, _)) = margin.filter(|(_, scope)| scope.lifts(gram.origin)) {
                    bld.trip.push((r, m, 0, 2.0));
                }
                layout[g] = Layout::Soc(r);
                nsoc += 1;
            }
        }
        // PSD triangle cones: s = svec(Q).
        let mut psd = Vec::new();
        for (g, gram) in program.grams().iter().enumerate() {
            let n = gram.order();
            if n >= 3 {
                let base = bld.row;
                bld.row += n * (n + 1) / 2;
                for j in 0..n {
                    for i in 0..=j {
                        let w = if i == j { -1.0 } else { -std::f64::consts::SQRT_2 };
                        bld.trip.push((base + crate::program::upper_index(i, j), gram.var(i, j), 0, w));
                    }
                    if let Some((m, _)) = margin.filter(|(_, scope)| scope.lifts(gram.origin)) {
                        bld.trip.push((base + crate::program::upper_index(j, j), m, 0, 1.0));
                    }
                }
                layout[g] = Layout::Psd(base);
                psd.push(n);
            }
        }
        let nrows = bld.row;
        // Objective.
        let mut q_terms = Vec::new();
        if let Some((sense, e)) = program.objective_record() {
            let sign = if *sense == Sense::Minimize { 1.0 } else { -1.0 };
            for (k, c) in e.terms() {
                if let Some(v) = k.var {
                    let pm = bld.pm(&k.params);
                    q_terms.push((v as usize, pm, sign * c));
                }
            }
        }
        // CSC pattern: sort triplets by (column, row), one slot per distinct position.
        let ncols = program.var_records().len();
        let mut trip = std::mem::take(&mut bld.trip);
        trip.sort_unstable_by_key(|&(r, c, _, _)| (c, r));
        let mut colptr = vec![0usize; ncols + 1];
        let mut rowval = Vec::with_capacity(trip.len());
        let mut slot_ptr = vec![0usize];
        let mut slot_terms = Vec::with_capacity(trip.len());
        let mut k = 0;
        for col in 0..ncols {
            while k < trip.len() && trip[k].1 as usize == col {
                let r = trip[k].0;
                rowval.push(r);
                while k < trip.len() && trip[k].1 as usize == col && trip[k].0 == r {
                    slot_terms.push((trip[k].2, trip[k].3));
                    k += 1;
                }
                slot_ptr.push(slot_terms.len());
            }
            colptr[col + 1] = rowval.len();
        }
        Ok(Compiled {
            ncols,
            nrows,
            nzero,
            nnonneg,
            nsoc,
            psd,
            pmonos: bld.pmonos,
            colptr,
            rowval,
            slot_ptr,
            slot_terms,
            b_terms: bld.b,
            q_terms,
            origins,
            layout,
            compile_time: t0.elapsed(),
            program,
        })
    }

    fn sizes(&self, nnz: usize, dropped: usize) -> ProblemSize {
        ProblemSize {
            columns: self.ncols,
            rows: self.nrows - dropped,
            nnz,
            zero_rows: self.nzero - dropped,
            nonneg_rows: self.nnonneg,
            soc_cones: self.nsoc,
            psd_orders: self.psd.clone(),
            gram_orders: self.program.grams().iter().map(|g| g.order()).collect(),
        }
    }
}

/// The numeric problem of one solve.
struct Numeric {
    a: CscMatrix<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    dropped: usize,
}

impl SosSolver {
    /// Compiles `program` (Gram layouts, cone rows, the sparsity pattern of `A`) with the
    /// program's current parameter values.
    pub fn new(program: &SosProgram, settings: SosSettings) -> Result<SosSolver> {
        crate::blas::single_threaded_unless_configured();
        let compiled = Compiled::new(program)?;
        Ok(SosSolver { theta: program.param_values(), compiled: Arc::new(compiled), settings })
    }

    /// A solver for `program` (a variant of this one's, e.g. with a reduced basis) with this
    /// solver's parameter values and settings.
    pub(crate) fn recompiled(&self, program: &SosProgram) -> Result<SosSolver> {
        let compiled = Compiled::new(program)?;
        Ok(SosSolver { theta: self.theta.clone(), compiled: Arc::new(compiled), settings: self.settings.clone() })
    }

    /// The compiled program.
    pub fn program(&self) -> &SosProgram {
        &self.compiled.program
    }

    /// Time spent compiling in [`SosSolver::new`].
    pub fn compile_time(&self) -> Duration {
        self.compiled.compile_time
    }

    /// The settings.
    pub fn settings(&self) -> &SosSettings {
        &self.settings
    }

    /// Replaces the settings (no recompilation).
    pub fn set_settings(&mut self, settings: SosSettings) {
        self.settings = settings;
    }

    /// Sets a parameter for the next solve.
    pub fn set_parameter(&mut self, p: Param, value: f64) -> Result<()> {
        if !value.is_finite() {
            return Err(SosError::Malformed(format!("parameter value {value} is not finite")));
        }
        match self.theta.get_mut(p.index()) {
            Some(t) => {
                *t = value;
                Ok(())
            }
            None => Err(SosError::Malformed(format!("parameter index {} does not belong to this program", p.index()))),
        }
    }

    /// A parameter's current value.
    pub fn parameter(&self, p: Param) -> Option<f64> {
        self.theta.get(p.index()).copied()
    }

    /// Sets the coefficients of a parameter polynomial to those of `q` for the next solve.
    pub fn set_parameter_polynomial(&mut self, pp: &ParameterPolynomial, q: &Polynomial) -> Result<()> {
        for (p, v) in pp.assignment(q)? {
            self.set_parameter(p, v)?;
        }
        Ok(())
    }

    /// Sizes of the conic problem (before dropping rows that the current parameters empty).
    pub fn sizes(&self) -> ProblemSize {
        let c = &self.compiled;
        c.sizes(c.slot_ptr.len() - 1, 0)
    }

    /// One line per Gram block: name, basis size and basis (the cost model: a block of order
    /// `n` adds a dense `n(n+1)/2`-square block to the KKT system).
    pub fn describe_bases(&self) -> String {
        let p = &self.compiled.program;
        let mut out = String::new();
        for g in p.grams() {
            let _ = writeln!(
                out,
                "{:<28} order {:>3}  {}",
                g.name,
                g.order(),
                crate::certificate::basis_to_string(&g.basis, &g.vars)
            );
        }
        for s in p.sos_records() {
            let _ = writeln!(
                out,
                "{:<28} Newton basis {} of full {} ({} candidates, {} hull LPs)",
                s.name, s.stats.basis, s.stats.full, s.stats.candidates, s.stats.lps
            );
        }
        out
    }

    fn numeric(&self) -> Result<std::result::Result<Numeric, (String, usize)>> {
        let c = &self.compiled;
        let pv: Vec<f64> = c.pmonos.iter().map(|m| m.iter().map(|&i| self.theta[i as usize]).product()).collect();
        let mut colptr = Vec::with_capacity(c.ncols + 1);
        let mut rowval = Vec::with_capacity(c.rowval.len());
        let mut nzval = Vec::with_capacity(c.rowval.len());
        let mut row_nnz = vec![0u32; c.nrows];
        colptr.push(0);
        for col in 0..c.ncols {
            for slot in c.colptr[col]..c.colptr[col + 1] {
                let v: f64 = c.slot_terms[c.slot_ptr[slot]..c.slot_ptr[slot + 1]]
                    .iter()
                    .map(|&(pm, a)| a * pv[pm as usize])
                    .sum();
                if !v.is_finite() {
                    return Err(SosError::Malformed(format!(
                        "a coefficient evaluates to {v} with the current parameters; use finite \
                         parameter values"
                    )));
                }
                if v != 0.0 {
                    let r = c.rowval[slot];
                    rowval.push(r);
                    nzval.push(v);
                    row_nnz[r] += 1;
                }
            }
            colptr.push(rowval.len());
        }
        let mut b = vec![0.0; c.nrows];
        for &(r, pm, a) in &c.b_terms {
            b[r] += a * pv[pm as usize];
        }
        let mut q = vec![0.0; c.ncols];
        for &(j, pm, a) in &c.q_terms {
            q[j] += a * pv[pm as usize];
        }
        if b.iter().chain(&q).any(|v| !v.is_finite()) {
            return Err(SosError::Malformed(
                "a constant or objective coefficient is not finite with the current parameters".into(),
            ));
        }
        // Empty zero-cone rows: 0 = b_r. Infeasible if b_r ≠ 0, otherwise dropped.
        let bmax = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let mut dropped = 0;
        let mut remap: Vec<usize> = (0..c.nrows).collect();
        for r in 0..c.nrows {
            if r < c.nzero && row_nnz[r] == 0 {
                if b[r].abs() > 8.0 * f64::EPSILON * bmax {
                    return Ok(Err((c.origins[r].what.clone(), dropped)));
                }
                dropped += 1;
                remap[r] = usize::MAX;
            } else {
                remap[r] = r - dropped;
            }
        }
        if dropped > 0 {
            for r in rowval.iter_mut() {
                *r = remap[*r];
            }
            let mut k = 0;
            b.retain(|_| {
                k += 1;
                remap[k - 1] != usize::MAX
            });
        }
        let m = c.nrows - dropped;
        let mut cones = Vec::new();
        if c.nzero > dropped {
            cones.push(SupportedConeT::ZeroConeT(c.nzero - dropped));
        }
        if c.nnonneg > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(c.nnonneg));
        }
        for _ in 0..c.nsoc {
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
        for &n in &c.psd {
            cones.push(SupportedConeT::PSDTriangleConeT(n));
        }
        let a = CscMatrix::new(m, c.ncols, colptr, rowval, nzval);
        Ok(Ok(Numeric { a, b, q, cones, dropped }))
    }

    /// Assembles the numbers for the current parameters, solves with Clarabel, extracts the
    /// solution and checks its certificate.
    ///
    /// Returns `Ok` for `Solved` and `AlmostSolved` (look at [`SosSolution::certified`]);
    /// infeasible, unbounded, iteration/time limits and numerical failures are errors that
    /// carry the [`SolveInfo`].
    pub fn solve(&self) -> Result<SosSolution> {
        let c = &self.compiled;
        let t0 = Instant::now();
        let numeric = self.numeric()?;
        let assembly_time = t0.elapsed();
        let mut info = SolveInfo {
            status: SolveStatus::Other,
            objective: f64::NAN,
            iterations: 0,
            compile_time: c.compile_time,
            assembly_time,
            setup_time: Duration::ZERO,
            solve_time: Duration::ZERO,
            check_time: Duration::ZERO,
            primal_residual: f64::NAN,
            dual_residual: f64::NAN,
            sizes: c.sizes(0, 0),
        };
        let num = match numeric {
            Ok(n) => n,
            Err((what, _)) => {
                info.status = SolveStatus::StructurallyInfeasible;
                return Err(SosError::Infeasible {
                    reason: format!(
                        "the {what} is non-zero but no product of Gram basis monomials produces \
                         it"
                    ),
                    info: Box::new(info),
                });
            }
        };
        info.sizes = c.sizes(num.a.nnz(), num.dropped);
        let n = c.ncols;
        let p = CscMatrix::zeros((n, n));
        let t1 = Instant::now();
        let mut settings = self.settings.clone();
        settings.kkt_solver = settings.kkt_solver.for_cones(&c.psd);
        let mut solver = DefaultSolver::new(&p, &num.q, &num.a, &num.b, &num.cones, settings.to_clarabel())
            .map_err(|e| SosError::Solver(e.to_string()))?;
        info.setup_time = t1.elapsed();
        let t2 = Instant::now();
        solver.solve();
        info.solve_time = t2.elapsed();
        let sol = &solver.solution;
        info.status = sol.status.into();
        info.iterations = sol.iterations;
        info.primal_residual = sol.r_prim;
        info.dual_residual = sol.r_dual;
        let boxed = |info: &SolveInfo| Box::new(info.clone());
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(SosError::Infeasible { reason: format!("Clarabel: {:?}", sol.status), info: boxed(&info) })
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                return Err(SosError::DualInfeasible { info: boxed(&info) })
            }
            SolverStatus::MaxIterations => return Err(SosError::IterationLimit { info: boxed(&info) }),
            SolverStatus::MaxTime => return Err(SosError::TimeLimit { info: boxed(&info) }),
            other => {
                return Err(SosError::NumericalTrouble { reason: format!("Clarabel: {other:?}"), info: boxed(&info) })
            }
        }
        // The certified point: Gram entries from the cone slacks s (strictly inside their cones).
        let mut x = sol.x.clone();
        let s = &sol.s;
        let shift = num.dropped;
        // With a Gram margin the slack is Q − mI: add m back on the diagonal.
        let margin = c.program.gram_margin_record().map(|(m, scope)| (sol.x[m.index()], scope));
        for (g, gram) in c.program.grams().iter().enumerate() {
            let m = margin.filter(|(_, scope)| scope.lifts(gram.origin)).map_or(0.0, |(m, _)| m);
            match c.layout[g] {
                Layout::Empty => {}
                Layout::Nonneg(r) => x[gram.var(0, 0) as usize] = s[r - shift] + m,
                Layout::Soc(r) => {
                    let (s0, s1, s2) = (s[r - shift], s[r + 1 - shift], s[r + 2 - shift]);
                    x[gram.var(0, 0) as usize] = 0.5 * (s0 + s2) + m;
                    x[gram.var(1, 1) as usize] = 0.5 * (s0 - s2) + m;
                    x[gram.var(0, 1) as usize] = 0.5 * s1;
                }
                Layout::Psd(base) => {
                    let n = gram.order();
                    for j in 0..n {
                        for i in 0..=j {
                            let v = s[base - shift + crate::program::upper_index(i, j)];
                            x[gram.var(i, j) as usize] =
                                if i == j { v + m } else { v * std::f64::consts::FRAC_1_SQRT_2 };
                        }
                    }
                }
            }
            // Zero in exact arithmetic (their rows say so); the solver's rounding is dropped.
            for v in gram.unused_slots() {
                x[v as usize] = 0.0;
            }
        }
        info.objective = match c.program.objective_record() {
            Some((_, e)) => e.eval(&x, &self.theta),
            None => 0.0,
        };
        let t3 = Instant::now();
        let certificate: Certificate = check(&c.program, &x, &self.theta, self.settings.check_tol);
        info.check_time = t3.elapsed();
        Ok(SosSolution {
            info,
            x,
            theta: self.theta.clone(),
            compiled: Arc::clone(&self.compiled),
            certificate,
            check_tol: self.settings.check_tol,
            facial: None,
        })
    }
}

impl SosProgram {
    /// Compiles and solves once (see [`SosSolver`] to re-solve).
    pub fn solve(&self, settings: &SosSettings) -> Result<SosSolution> {
        SosSolver::new(self, settings.clone())?.solve()
    }
}
