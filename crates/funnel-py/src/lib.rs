//! PyO3 bindings: the `funnelgen` Python package's compiled core, `funnelgen._funnelgen`.
//!
//! One file per kind of object: polynomials, systems, generators (numpy batches), synthesis,
//! and planning (scenes, plans, the planner). Every fallible call maps the core's, the solver
//! layer's and the planner's errors to `funnelgen.FunnelError` (a `ValueError`) with the same
//! message; nothing panics across the boundary. Long work runs without the GIL and stops on
//! Ctrl-C (the `interrupt` module).

mod args;
mod arrays;
mod error;
mod generator;
mod interrupt;
mod json;
mod planning;
mod polynomial;
mod synthesis;
mod system;

use pyo3::prelude::*;

/// The compiled module `funnelgen._funnelgen`.
#[pymodule]
fn _funnelgen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FunnelError", py.get_type::<error::FunnelError>())?;
    m.add("NoPlanFound", py.get_type::<error::NoPlanFound>())?;
    m.add("InvalidScene", py.get_type::<error::InvalidScene>())?;
    m.add("InvalidPlan", py.get_type::<error::InvalidPlan>())?;
    m.add_class::<polynomial::Polynomial>()?;
    m.add_class::<system::System>()?;
    m.add_class::<generator::FunnelGenerator>()?;
    m.add_class::<generator::VerifyReport>()?;
    m.add_class::<synthesis::SdpRecord>()?;
    m.add_class::<synthesis::SynthesisResult>()?;
    m.add_function(wrap_pyfunction!(synthesis::synthesize, m)?)?;
    planning::register(m)?;
    Ok(())
}
