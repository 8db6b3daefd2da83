//! PyO3 bindings: the `funnelgen` Python package.
//!
//! Every fallible call maps [`funnel_core::CoreError`] to `funnelgen.FunnelError` (a
//! `ValueError`) with the same message; nothing panics across the boundary.

use funnel_core::{CoreError, FunnelEvaluator, FunnelGenerator as CoreGenerator, Polynomial as CorePolynomial};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::HashMap;

create_exception!(_funnelgen, FunnelError, PyValueError, "An error reported by funnelgen's core.");

fn err(e: CoreError) -> PyErr {
    FunnelError::new_err(e.to_string())
}

/// A sparse multivariate polynomial with named variables.
#[pyclass(module = "funnelgen", name = "Polynomial", frozen)]
#[derive(Clone)]
struct Polynomial(CorePolynomial);

#[pymethods]
impl Polynomial {
    /// Reads the JSON form `{"vars": [...], "terms": [[[exponents], coefficient], ...]}`.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        serde_json::from_str(text).map(Polynomial).map_err(|e| FunnelError::new_err(e.to_string()))
    }

    /// The polynomial of a single variable.
    #[staticmethod]
    fn var(name: &str) -> Self {
        Polynomial(CorePolynomial::var(name))
    }

    /// The JSON form.
    fn to_json(&self) -> String {
        serde_json::to_string(&self.0).expect("polynomials serialise")
    }

    /// Variable names.
    #[getter]
    fn vars(&self) -> Vec<String> {
        self.0.vars().to_vec()
    }

    /// Total degree.
    fn degree(&self) -> u32 {
        self.0.degree()
    }

    /// Evaluates with a dict of variable values; every variable that occurs needs one.
    fn __call__(&self, values: HashMap<String, f64>) -> PyResult<f64> {
        let a: Vec<(&str, f64)> = values.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        self.0.eval_named(&a).map_err(err)
    }

    /// The partial derivative with respect to `name`.
    fn derivative(&self, name: &str) -> Self {
        Polynomial(self.0.derivative(name))
    }

    fn __add__(&self, o: &Polynomial) -> Self {
        Polynomial(&self.0 + &o.0)
    }

    fn __sub__(&self, o: &Polynomial) -> Self {
        Polynomial(&self.0 - &o.0)
    }

    fn __mul__(&self, o: &Polynomial) -> Self {
        Polynomial(&self.0 * &o.0)
    }

    fn __eq__(&self, o: &Polynomial) -> bool {
        self.0 == o.0
    }

    fn __str__(&self) -> String {
        self.0.to_string()
    }

    fn __repr__(&self) -> String {
        format!("Polynomial({})", self.0)
    }
}

/// A certified funnel generator read from a `funnelgen.generator/1` file.
#[pyclass(module = "funnelgen", name = "FunnelGenerator", frozen)]
struct FunnelGenerator {
    data: CoreGenerator,
    eval: FunnelEvaluator,
}

impl FunnelGenerator {
    fn wrap(data: CoreGenerator) -> PyResult<Self> {
        let eval = data.evaluator().map_err(err)?;
        Ok(Self { data, eval })
    }
}

#[pymethods]
impl FunnelGenerator {
    /// Reads a generator file.
    #[staticmethod]
    fn load(path: &str) -> PyResult<Self> {
        Self::wrap(CoreGenerator::load(std::path::Path::new(path)).map_err(err)?)
    }

    /// Reads a generator from its JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::wrap(CoreGenerator::from_json(text).map_err(err)?)
    }

    /// The JSON text.
    fn to_json(&self) -> String {
        self.data.to_json()
    }

    /// The generator's name.
    #[getter]
    fn name(&self) -> String {
        self.data.name.clone()
    }

    /// Error variable names.
    #[getter]
    fn error_vars(&self) -> Vec<String> {
        self.data.error_vars.clone()
    }

    /// Reference state variable names.
    #[getter]
    fn ref_state_vars(&self) -> Vec<String> {
        self.data.ref_state_vars.clone()
    }

    /// Reference input variable names.
    #[getter]
    fn ref_input_vars(&self) -> Vec<String> {
        self.data.ref_input_vars.clone()
    }

    /// The level β.
    #[getter]
    fn beta(&self) -> f64 {
        self.data.beta
    }

    /// True only if the certificate check passed (and the Monte Carlo check, if run, saw no escape).
    #[getter]
    fn certified(&self) -> bool {
        self.data.certificate.is_certified()
    }

    /// V̂(t, e, x_r).
    #[pyo3(signature = (e, x_r, t = 0.0))]
    fn value(&self, e: Vec<f64>, x_r: Vec<f64>, t: f64) -> PyResult<f64> {
        self.eval.value(t, &e, &x_r).map_err(err)
    }

    /// True if V̂(t, e, x_r) ≤ β.
    #[pyo3(signature = (e, x_r, t = 0.0))]
    fn contains_error(&self, e: Vec<f64>, x_r: Vec<f64>, t: f64) -> PyResult<bool> {
        self.eval.contains_error(t, &e, &x_r).map_err(err)
    }

    /// The input u = K̂(t, e, x_r, u_r).
    #[pyo3(signature = (e, x_r, u_r, t = 0.0))]
    fn feedback(&self, e: Vec<f64>, x_r: Vec<f64>, u_r: Vec<f64>, t: f64) -> PyResult<Vec<f64>> {
        let mut u = vec![0.0; self.eval.num_inputs()];
        self.eval.feedback(t, &e, &x_r, &u_r, &mut u).map_err(err)?;
        Ok(u)
    }

    /// The cross-section projected on the given error coordinates: (centre, shape matrix).
    #[pyo3(signature = (x_r, coords, t = 0.0))]
    fn project(&self, x_r: Vec<f64>, coords: Vec<usize>, t: f64) -> PyResult<(Vec<f64>, Vec<Vec<f64>>)> {
        let el = self.eval.project(t, &x_r, &coords).map_err(err)?;
        let k = coords.len();
        let shape = (0..k).map(|i| (0..k).map(|j| el.shape[(i, j)]).collect()).collect();
        Ok((el.center.iter().copied().collect(), shape))
    }

    fn __repr__(&self) -> String {
        format!("FunnelGenerator(name={:?}, errors={:?})", self.data.name, self.data.error_vars)
    }
}

/// The compiled module `funnelgen._funnelgen`.
#[pymodule]
fn _funnelgen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FunnelError", m.py().get_type::<FunnelError>())?;
    m.add_class::<Polynomial>()?;
    m.add_class::<FunnelGenerator>()?;
    Ok(())
}
