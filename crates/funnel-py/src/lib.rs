//! PyO3 bindings: the `funnelgen` Python package.
//!
//! Every fallible call maps [`funnel_core::CoreError`] and [`funnel_sos::SosError`] to
//! `funnelgen.FunnelError` (a `ValueError`) with the same message; nothing panics across the
//! boundary.

use funnel_core::{
    CancelFlag, CoreError, ErrorDynamics, FunnelEvaluator, FunnelGenerator as CoreGenerator, Interval, NamedBox,
    Polynomial as CorePolynomial, System as CoreSystem, VerifyOptions,
};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::HashMap;

create_exception!(_funnelgen, FunnelError, PyValueError, "An error reported by funnelgen's core.");

fn err(e: CoreError) -> PyErr {
    FunnelError::new_err(e.to_string())
}

fn sos_err(e: funnel_sos::SosError) -> PyErr {
    FunnelError::new_err(e.to_string())
}

/// Runs `work` without the GIL on a worker thread, while this thread checks for signals every
/// 50 ms. On a signal (Ctrl-C: `KeyboardInterrupt`) the work's [`CancelFlag`] is raised, the
/// worker is awaited — it stops at its next check, between verification runs or after the SDP
/// in progress, having written nothing — and the signal's exception is raised.
fn interruptible<T: Send>(py: Python<'_>, cancel: &CancelFlag, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.allow_threads(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(work);
            let mut raised = None;
            while !worker.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(50));
                if raised.is_none() {
                    if let Err(e) = Python::with_gil(|py| py.check_signals()) {
                        cancel.cancel();
                        raised = Some(e);
                    }
                }
            }
            let out = worker.join().map_err(|_| FunnelError::new_err("the worker thread panicked"))?;
            match raised {
                Some(e) => Err(e),
                None => Ok(out),
            }
        })
    })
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

    fn __mul__(&self, o: &Polynomial) -> PyResult<Self> {
        // Checked: a product past the degree or size limit is a FunnelError, not a panic.
        self.0.try_mul(&o.0).map(Polynomial).map_err(err)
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

/// A dynamical system with its reference model and error map (built-in or from a TOML spec).
#[pyclass(module = "funnelgen", name = "System", frozen)]
struct System(CoreSystem);

#[pymethods]
impl System {
    /// A built-in system (`pendulum`, `bicycle`, `double_integrator`) or a spec file's path.
    #[staticmethod]
    fn load(name_or_path: &str) -> PyResult<Self> {
        CoreSystem::load(name_or_path).map(System).map_err(err)
    }

    /// A system from the TOML text of a spec.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        CoreSystem::from_toml_str(text).map(System).map_err(err)
    }

    /// The names of the built-in systems.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        CoreSystem::builtin_names()
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> String {
        self.0.name.clone()
    }

    /// State names.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.0.states.clone()
    }

    /// Input names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.0.inputs.clone()
    }

    /// Disturbance names.
    #[getter]
    fn disturbances(&self) -> Vec<String> {
        self.0.disturbances.clone()
    }

    /// Error variable names.
    #[getter]
    fn error_vars(&self) -> Vec<String> {
        self.0.error_vars()
    }

    /// ẋ = f(x, u, d) with exact trigonometry.
    #[pyo3(signature = (x, u, d = None))]
    fn f(&self, x: Vec<f64>, u: Vec<f64>, d: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
        let d = d.unwrap_or_else(|| vec![0.0; self.0.n_disturbances()]);
        check_len("x", x.len(), self.0.n_states())?;
        check_len("u", u.len(), self.0.n_inputs())?;
        check_len("d", d.len(), self.0.n_disturbances())?;
        let mut out = vec![0.0; self.0.n_states()];
        self.0.f(&x, &u, &d, &mut out);
        Ok(out)
    }

    /// The error e(x, x_r).
    fn error(&self, x: Vec<f64>, x_r: Vec<f64>) -> PyResult<Vec<f64>> {
        check_len("x", x.len(), self.0.n_states())?;
        check_len("x_r", x_r.len(), self.0.n_states())?;
        let mut e = vec![0.0; self.0.n_states()];
        self.0.error(&x, &x_r, &mut e);
        Ok(e)
    }

    /// The polynomial error dynamics over a domain `{name: (lo, hi)}` (reference variables and
    /// errors), as the dict `{"error_vars", "dynamics", "remainders", ...}`; polynomials are
    /// given in their JSON form.
    #[pyo3(signature = (domain, taylor_degree = 3))]
    fn error_dynamics(
        &self,
        py: Python<'_>,
        domain: HashMap<String, (f64, f64)>,
        taylor_degree: u32,
    ) -> PyResult<PyObject> {
        let mut b = NamedBox::new();
        let mut names: Vec<&String> = domain.keys().collect();
        names.sort();
        for n in names {
            let (lo, hi) = domain[n];
            b.set(n, Interval::checked(n, lo, hi).map_err(err)?);
        }
        let f = ErrorDynamics::build(&self.0, &b, taylor_degree).map_err(err)?;
        let json = serde_json::to_string(&f.to_json()).expect("serialises");
        let module = py.import("json")?;
        Ok(module.call_method1("loads", (json,))?.unbind())
    }

    fn __repr__(&self) -> String {
        format!("System({:?}, states={:?}, inputs={:?})", self.0.name, self.0.states, self.0.inputs)
    }
}

fn check_len(what: &str, got: usize, want: usize) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(FunnelError::new_err(format!("{what} has {got} entries, expected {want}")))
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

    /// The Monte Carlo check on the true system (as `funnel verify`, docs/GUIDE.md §4): a dict
    /// with `trials`, `funnel_escapes`, `tracking_escapes`, `max_level` and `seconds`.
    /// Runs without holding the GIL; Ctrl-C stops it between runs and raises `KeyboardInterrupt`.
    #[pyo3(signature = (trials = 1000, seed = 1, duration = 3.0))]
    fn verify(&self, py: Python<'_>, trials: u64, seed: u64, duration: f64) -> PyResult<HashMap<String, f64>> {
        let system = self.data.system().map_err(err)?;
        let cancel = CancelFlag::new();
        let opts = VerifyOptions { trials, seed, duration, cancel: Some(cancel.clone()), ..VerifyOptions::default() };
        let r = interruptible(py, &cancel, || funnel_core::verify(&self.data, &system, &opts))?.map_err(err)?;
        Ok(HashMap::from([
            ("trials".to_string(), r.result.trials as f64),
            ("funnel_escapes".to_string(), r.result.funnel_escapes as f64),
            ("tracking_escapes".to_string(), r.result.tracking_escapes as f64),
            ("max_level".to_string(), r.result.max_level),
            ("seconds".to_string(), r.seconds),
        ]))
    }

    fn __repr__(&self) -> String {
        format!("FunnelGenerator(name={:?}, errors={:?})", self.data.name, self.data.error_vars)
    }
}

/// Synthesises a funnel generator from a system whose spec has a `[synthesis]` table
/// (as `funnel synth`, docs/GUIDE.md §3): bisection over the region scale `p`, alternation,
/// shape search, the certificate check. Runs without holding the GIL; Ctrl-C stops it within
/// one SDP and raises `KeyboardInterrupt`.
///
/// Returns a dict: `generator` (a certified [`FunnelGenerator`], or `None` when no `p`
/// certified), `p_certified`, `p_failed` (the bracket; `None` where absent), `region`
/// (`{name: (lo, hi)}` of the certified region, empty without a certificate), `gamma`,
/// `margins` (`{check: margin}`), `sdps` (number solved) and `seconds`.
#[pyfunction]
fn synthesize(py: Python<'_>, system: &System) -> PyResult<PyObject> {
    use pyo3::types::PyDict;
    let sys = &system.0;
    let spec = funnel_sos::synthesis::SynthesisSpec::from_system(sys).map_err(sos_err)?;
    let cancel = CancelFlag::new();
    let opts = funnel_sos::synthesis::SynthesisOptions { cancel: Some(cancel.clone()), ..Default::default() };
    let r = interruptible(py, &cancel, || funnel_sos::synthesis::synthesize(sys, &spec, &opts, &mut |_| {}))?
        .map_err(sos_err)?;
    let out = PyDict::new(py);
    let gamma = r.generator.as_ref().and_then(|g| g.certificate.gamma);
    let generator = match r.generator {
        Some(g) => Some(Py::new(py, FunnelGenerator::wrap(g)?)?),
        None => None,
    };
    out.set_item("generator", generator)?;
    out.set_item("p_certified", r.p_certified)?;
    out.set_item("p_failed", r.p_failed)?;
    let region: HashMap<String, (f64, f64)> = r
        .region
        .as_ref()
        .map(|b| b.iter().map(|(n, iv)| (n.to_string(), (iv.lo, iv.hi))).collect())
        .unwrap_or_default();
    out.set_item("region", region)?;
    out.set_item("gamma", gamma)?;
    let margins: HashMap<String, f64> = r.margins.iter().cloned().collect();
    out.set_item("margins", margins)?;
    out.set_item("sdps", r.sdps.len())?;
    out.set_item("seconds", r.total_time.as_secs_f64())?;
    Ok(out.into_any().unbind())
}

/// The compiled module `funnelgen._funnelgen`.
#[pymodule]
fn _funnelgen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FunnelError", m.py().get_type::<FunnelError>())?;
    m.add_class::<Polynomial>()?;
    m.add_class::<FunnelGenerator>()?;
    m.add_class::<System>()?;
    m.add_function(wrap_pyfunction!(synthesize, m)?)?;
    Ok(())
}
