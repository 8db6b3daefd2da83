//! A program compiled into Clarabel's conic form: the structure [`crate::sdp::SosSolver`] builds
//! once and every solution shares.

use crate::program::SosProgram;
use std::time::Duration;

/// Where a Gram block lives among the cone rows.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Layout {
    Empty,
    Nonneg(usize),
    Soc(usize),
    Psd(usize),
}

/// Where a zero-cone row comes from (for diagnostics).
#[derive(Clone, Debug)]
pub(crate) struct Origin {
    pub(crate) what: String,
}

/// The compiled conic structure of a program.
#[derive(Debug)]
pub(crate) struct Compiled {
    pub(crate) program: SosProgram,
    pub(crate) ncols: usize,
    pub(crate) nrows: usize,
    pub(crate) nzero: usize,
    pub(crate) nnonneg: usize,
    pub(crate) nsoc: usize,
    pub(crate) psd: Vec<usize>,
    /// Parameter monomials; index 0 is the empty monomial `1`.
    pub(crate) pmonos: Vec<Vec<u32>>,
    pub(crate) colptr: Vec<usize>,
    pub(crate) rowval: Vec<usize>,
    pub(crate) slot_ptr: Vec<usize>,
    pub(crate) slot_terms: Vec<(u32, f64)>,
    pub(crate) b_terms: Vec<(usize, u32, f64)>,
    pub(crate) q_terms: Vec<(usize, u32, f64)>,
    pub(crate) origins: Vec<Origin>,
    pub(crate) layout: Vec<Layout>,
    pub(crate) compile_time: Duration,
}
