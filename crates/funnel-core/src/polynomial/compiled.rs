//! Allocation-free repeated evaluation by a multivariate Horner scheme.

use super::{powu, Polynomial};
use crate::error::{CoreError, Result};
use std::cell::RefCell;
use std::collections::BTreeMap;

/// Largest dense monomial table the block evaluator uses (beyond it, sparse Horner).
const MAX_DENSE: usize = 8192;

thread_local! {
    /// Per-thread scratch for the monomial table; grows once, then evaluation never allocates.
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Stack capacity of the Horner evaluator; the depth needed is at most `num_vars + 1`.
const STACK: usize = 48;

#[derive(Clone, Copy, Debug)]
enum Op {
    /// Push a constant.
    Push(f64),
    /// `top += c`.
    AddConst(f64),
    /// `top *= x[var]`.
    MulVar(u32),
    /// `top *= x[var]^k`, `k ≥ 2`.
    MulPow(u32, i32),
    /// Pop `b`; `top += b`.
    Add,
}

/// A polynomial compiled for fast evaluation at points given in a fixed variable order.
///
/// Two schemes, chosen at compilation:
///
/// * **Graded monomial blocks** when the polynomial is not too sparse in the variables it uses
///   (its term count is at least a quarter of the dense count `C(n + d, d)`): the monomials of
///   degree `k` are laid out as segments `S_{k,i} = x_i · (monomials of degree k − 1 whose
///   smallest variable index is ≥ i)`, each a contiguous tail of the previous degree's block, so
///   all monomials come from one multiply each in straight vectorisable loops, and `p(x)` is a
///   dot product with the coefficient vector. The table lives in a per-thread scratch buffer
///   that is allocated once.
/// * **Sparse Horner** otherwise: the polynomial is rewritten as a nested Horner scheme in
///   the variables, in the order given at compilation:
///   `p = (…(q_{k_1} x^{k_1-k_2} + q_{k_2}) x^{k_2-k_3} + …) x^{k_m}` with each `q_k` free of
///   `x` and compiled the same way in the remaining variables. Evaluation runs the resulting
///   straight-line program on a fixed-size stack: no heap allocation, roughly one multiply and
///   one add per term.
#[derive(Clone, Debug)]
pub struct CompiledPolynomial {
    vars: Vec<String>,
    scheme: Scheme,
}

/// A term as `(coefficient, [(variable, power)])`.
type FlatTerm = (f64, Vec<(u32, u32)>);

#[derive(Clone, Debug)]
enum Scheme {
    Dense(DenseBlocks),
    Horner(Vec<Op>),
    /// Fallback when the Horner stack would be too deep (more than `STACK − 1` variables).
    Terms(Vec<FlatTerm>),
}

impl CompiledPolynomial {
    /// Compiles `p` for evaluation at points `x` whose entries follow `order`.
    ///
    /// Fails with [`CoreError::MissingVariable`] if a variable of `p` is not in `order`.
    pub fn new<S: AsRef<str>>(p: &Polynomial, order: &[S]) -> Result<Self> {
        let aligned = p.with_vars(order)?;
        let vars: Vec<String> = aligned.vars().to_vec();
        let terms: Vec<(&[u32], f64)> = aligned.terms().map(|(m, c)| (m.exponents(), c)).collect();
        if vars.len() + 1 >= STACK {
            let flat = terms
                .iter()
                .map(|(e, c)| {
                    let f = e.iter().enumerate().filter(|(_, k)| **k > 0).map(|(i, k)| (i as u32, *k)).collect();
                    (*c, f)
                })
                .collect();
            return Ok(Self { vars, scheme: Scheme::Terms(flat) });
        }
        if let Some(dense) = DenseBlocks::new(&terms, vars.len()) {
            return Ok(Self { vars, scheme: Scheme::Dense(dense) });
        }
        let mut ops = Vec::new();
        if !terms.is_empty() {
            horner(&terms, 0, vars.len(), &mut ops);
        }
        Ok(Self { vars, scheme: Scheme::Horner(ops) })
    }

    /// Compiles over the polynomial's own variable order.
    pub fn from_polynomial(p: &Polynomial) -> Self {
        Self::new(p, p.vars()).expect("a polynomial's own variables cover it")
    }

    /// The variable order of evaluation points.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// Number of entries an evaluation point must have.
    pub fn num_vars(&self) -> usize {
        self.vars.len()
    }

    /// Evaluates at `x` (entries in [`Self::vars`] order), or fails if `x` has the wrong length.
    pub fn try_eval(&self, x: &[f64]) -> Result<f64> {
        if x.len() != self.vars.len() {
            return Err(CoreError::InvalidPolynomial(format!(
                "evaluation point has {} values for {} variables {:?}",
                x.len(),
                self.vars.len(),
                self.vars
            )));
        }
        Ok(self.eval(x))
    }

    /// Evaluates at `x` (entries in [`Self::vars`] order). No heap allocation.
    ///
    /// # Panics
    /// If `x` is shorter than [`Self::num_vars`]; use [`Self::try_eval`] on untrusted input.
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        assert!(x.len() >= self.vars.len(), "evaluation point too short for {:?}", self.vars);
        let ops = match &self.scheme {
            Scheme::Dense(d) => {
                return SCRATCH.with(|s| match s.try_borrow_mut() {
                    Ok(mut buf) => d.eval(x, &mut buf),
                    // Re-entrant use on this thread (not done by this crate): a fresh table.
                    Err(_) => d.eval(x, &mut Vec::new()),
                });
            }
            Scheme::Terms(terms) => {
                return terms
                    .iter()
                    .map(|(c, f)| c * f.iter().map(|&(i, k)| powu(x[i as usize], k)).product::<f64>())
                    .sum()
            }
            Scheme::Horner(ops) => ops,
        };
        let mut stack = [0.0f64; STACK];
        let mut sp = 0usize; // number of live entries
        for op in ops {
            match *op {
                Op::Push(c) => {
                    stack[sp] = c;
                    sp += 1;
                }
                Op::AddConst(c) => stack[sp - 1] += c,
                Op::MulVar(i) => stack[sp - 1] *= x[i as usize],
                Op::MulPow(i, k) => stack[sp - 1] *= x[i as usize].powi(k),
                Op::Add => {
                    sp -= 1;
                    stack[sp - 1] += stack[sp];
                }
            }
        }
        if sp == 0 {
            0.0
        } else {
            stack[0]
        }
    }
}

/// Emits the Horner program for `terms` (all with equal exponents in variables `< v`).
fn horner(terms: &[(&[u32], f64)], v: usize, n: usize, ops: &mut Vec<Op>) {
    if v == n {
        ops.push(Op::Push(terms.iter().map(|(_, c)| c).sum()));
        return;
    }
    let mut groups: BTreeMap<u32, Vec<(&[u32], f64)>> = BTreeMap::new();
    for &(e, c) in terms {
        groups.entry(e[v]).or_default().push((e, c));
    }
    let mut prev: Option<u32> = None;
    for (&k, group) in groups.iter().rev() {
        if let Some(pk) = prev {
            mul_pow(ops, v, pk - k);
            horner(group, v + 1, n, ops);
            // Peephole: `Push c; Add` is `AddConst c`.
            if let Some(Op::Push(c)) = ops.last().copied() {
                ops.pop();
                ops.push(Op::AddConst(c));
            } else {
                ops.push(Op::Add);
            }
        } else {
            horner(group, v + 1, n, ops);
        }
        prev = Some(k);
    }
    mul_pow(ops, v, prev.unwrap_or(0));
}

/// Emits `top *= x[v]^k`. A `k` beyond `i32::MAX` (only from hand-built exponents) is split
/// into several `powi` factors rather than wrapped to a negative `i32`.
fn mul_pow(ops: &mut Vec<Op>, v: usize, k: u32) {
    let mut k = k;
    while k > i32::MAX as u32 {
        ops.push(Op::MulPow(v as u32, i32::MAX));
        k -= i32::MAX as u32;
    }
    match k {
        0 => {}
        1 => ops.push(Op::MulVar(v as u32)),
        _ => ops.push(Op::MulPow(v as u32, k as i32)),
    }
}

/// The graded monomial-block layout (see [`CompiledPolynomial`]).
#[derive(Clone, Debug)]
struct DenseBlocks {
    /// Input indices of the variables used, in block order.
    used: Vec<usize>,
    /// For each degree `k ≥ 1` and used variable `i`: the tail start (absolute index) in the
    /// block of degree `k − 1`; the tail ends where that block ends.
    tails: Vec<Vec<usize>>,
    /// Start of each degree's block; `block_start[k + 1]` is its end.
    block_start: Vec<usize>,
    /// Coefficient of every monomial in table order (zero where the polynomial has no term).
    coefs: Vec<f64>,
}

impl DenseBlocks {
    fn new(terms: &[(&[u32], f64)], nvars: usize) -> Option<Self> {
        if terms.is_empty() {
            return None;
        }
        let used: Vec<usize> = (0..nvars).filter(|&v| terms.iter().any(|(e, _)| e[v] > 0)).collect();
        let n = used.len();
        // Saturating: a hand-built exponent vector may overflow a u32 sum; any degree that
        // large makes the dense count exceed MAX_DENSE at once.
        let deg =
            terms.iter().map(|(e, _)| e.iter().fold(0u32, |d, &k| d.saturating_add(k))).max().unwrap_or(0) as usize;
        // Dense count C(n + deg, deg), computed without overflow.
        let mut count = 1usize;
        for k in 1..=deg {
            count = count.checked_mul(n + k)? / k;
            if count > MAX_DENSE {
                return None;
            }
        }
        if 4 * terms.len() < count {
            return None;
        }
        // Build the table: exponents (over `used`) of every monomial, and minimum variable index.
        let mut table: Vec<(Vec<u32>, usize)> = vec![(vec![0; n], n)];
        let mut block_start = vec![0, 1];
        let mut tails = Vec::with_capacity(deg);
        for k in 1..=deg {
            let (ps, pe) = (block_start[k - 1], block_start[k]);
            let mut tail_k = Vec::with_capacity(n);
            for i in 0..n {
                // Monomials of the previous block with minimum index ≥ i form a tail: the block
                // is ordered by minimum index (segments i = 0, 1, …), the constant counts as n.
                let ts = (ps..pe).find(|&j| table[j].1 >= i).unwrap_or(pe);
                tail_k.push(ts);
                for j in ts..pe {
                    let mut e = table[j].0.clone();
                    e[i] += 1;
                    table.push((e, i));
                }
            }
            tails.push(tail_k);
            block_start.push(table.len());
        }
        let index: std::collections::HashMap<Vec<u32>, usize> =
            table.iter().enumerate().map(|(j, (e, _))| (e.clone(), j)).collect();
        let mut coefs = vec![0.0; table.len()];
        for (e, c) in terms {
            let key: Vec<u32> = used.iter().map(|&v| e[v]).collect();
            coefs[index[&key]] += c;
        }
        Some(Self { used, tails, block_start, coefs })
    }

    #[inline]
    fn eval(&self, x: &[f64], buf: &mut Vec<f64>) -> f64 {
        // The top-degree block is never stored: each of its segments contributes
        // `x_i · ⟨coefs_segment, tail⟩`, which saves a multiply and a store per top monomial.
        let top = self.tails.len();
        if top == 0 {
            return self.coefs[0];
        }
        let stored = self.block_start[top];
        if buf.len() < stored {
            buf.resize(stored, 0.0);
        }
        buf[0] = 1.0;
        for (k, tails) in self.tails[..top.saturating_sub(1)].iter().enumerate() {
            let (ps, pe) = (self.block_start[k], self.block_start[k + 1]);
            let (prev, cur) = buf.split_at_mut(pe);
            let prev = &prev[ps..];
            let mut out = 0;
            for (&v, &ts) in self.used.iter().zip(tails) {
                let xi = x[v];
                let src = &prev[ts - ps..];
                let dst = &mut cur[out..out + src.len()];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d = xi * s;
                }
                out += src.len();
            }
        }
        let mut sum = dot(&self.coefs[..stored], &buf[..stored]);
        let pe = self.block_start[top];
        let mut c = stored;
        for (&v, &ts) in self.used.iter().zip(&self.tails[top - 1]) {
            let len = pe - ts;
            sum += x[v] * dot(&self.coefs[c..c + len], &buf[ts..pe]);
            c += len;
        }
        sum
    }
}

/// `Σ aᵢbᵢ` with four independent accumulators, so the compiler can vectorise it (a single
/// running sum is a serial dependency chain in IEEE order).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() / 4 * 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}
