//! Allocation-free repeated evaluation by a multivariate Horner scheme.

use super::Polynomial;
use crate::error::{CoreError, Result};
use std::collections::BTreeMap;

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
/// The polynomial is rewritten as a nested Horner scheme in the variables, in the order given
/// at compilation: `p = (…(q_{k_1} x^{k_1-k_2} + q_{k_2}) x^{k_2-k_3} + …) x^{k_m}` with each
/// `q_k` free of `x` and compiled the same way in the remaining variables. Evaluation runs the
/// resulting straight-line program on a fixed-size stack: no heap allocation, roughly one
/// multiply and one add per term.
#[derive(Clone, Debug)]
pub struct CompiledPolynomial {
    vars: Vec<String>,
    ops: Vec<Op>,
    /// Fallback when the Horner stack would be too deep (more than `STACK − 1` variables):
    /// `(coefficient, [(var, power)])` per term.
    terms: Option<Vec<(f64, Vec<(u32, i32)>)>>,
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
                    let f = e
                        .iter()
                        .enumerate()
                        .filter(|(_, k)| **k > 0)
                        .map(|(i, k)| (i as u32, *k as i32))
                        .collect();
                    (*c, f)
                })
                .collect();
            return Ok(Self { vars, ops: Vec::new(), terms: Some(flat) });
        }
        let mut ops = Vec::new();
        if !terms.is_empty() {
            horner(&terms, 0, vars.len(), &mut ops);
        }
        Ok(Self { vars, ops, terms: None })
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
        if let Some(terms) = &self.terms {
            return terms
                .iter()
                .map(|(c, f)| c * f.iter().map(|&(i, k)| x[i as usize].powi(k)).product::<f64>())
                .sum();
        }
        let mut stack = [0.0f64; STACK];
        let mut sp = 0usize; // number of live entries
        for op in &self.ops {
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

fn mul_pow(ops: &mut Vec<Op>, v: usize, k: u32) {
    match k {
        0 => {}
        1 => ops.push(Op::MulVar(v as u32)),
        _ => ops.push(Op::MulPow(v as u32, k as i32)),
    }
}
