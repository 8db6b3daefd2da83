//! `funnelgen.System`: a dynamical system with its reference model and error map.

use crate::arrays::{batch_size, mat2, vec1, Arg};
use crate::error::err;
use funnel_core::{ErrorDynamics, Interval, NamedBox, System as CoreSystem};
use pyo3::prelude::*;
use std::collections::HashMap;

/// A dynamical system with its reference model and error map (built-in or from a TOML spec).
#[pyclass(module = "funnelgen", name = "System", frozen)]
pub(crate) struct System(pub(crate) CoreSystem);

/// A `(k, 2)` array of `[lo, hi]` rows.
fn bounds<'py>(py: Python<'py>, b: &[Interval]) -> Bound<'py, numpy::PyArray2<f64>> {
    mat2(py, b.len(), 2, b.iter().flat_map(|i| [i.lo, i.hi]).collect())
}

#[pymethods]
impl System {
    /// A built-in system (`pendulum`, `bicycle`, `double_integrator`) or a spec file's path
    /// (a str or an os.PathLike).
    #[staticmethod]
    fn load(name_or_path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = crate::args::path("name_or_path", name_or_path)?;
        let text = path.to_str().ok_or_else(|| crate::error::fail(format!("{} is not UTF-8", path.display())))?;
        CoreSystem::load(text).map(System).map_err(err)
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

    /// The TOML text of the spec the system was built from.
    fn to_toml(&self) -> String {
        self.0.spec.source.clone()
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

    /// The frame in words — the position states, the heading and its convention, declared or
    /// recognised (docs/ROBOTS.md §2) — or `None` for a system without a workspace position.
    #[getter]
    fn frame(&self) -> Option<String> {
        self.0.frame().map(|f| f.describe(&self.0.states))
    }

    /// The indices of the position states (the plane's two, or three with a height), or `None`.
    #[getter]
    fn position_states(&self) -> Option<Vec<usize>> {
        self.0.frame().map(|f| f.position.clone())
    }

    /// The input box `U`: one `[lo, hi]` row per input.
    #[getter]
    fn input_bounds<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        bounds(py, &self.0.input_bounds)
    }

    /// The disturbance box `D`: one `[lo, hi]` row per disturbance.
    #[getter]
    fn disturbance_bounds<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        bounds(py, &self.0.disturbance_bounds)
    }

    /// `ẋ = f(x, u, d)` with exact trigonometry. `x` is `(n,)` or `(N, n)`, `u` `(m,)` or
    /// `(N, m)`, `d` likewise (zero when omitted); the result is `(n,)` or `(N, n)`.
    #[pyo3(signature = (x, u, d = None))]
    fn f<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyObject> {
        let s = &self.0;
        let (n, nd) = (s.n_states(), s.n_disturbances());
        let (xa, ua) = (Arg::new("x", x)?, Arg::new("u", u)?);
        let da = d.filter(|d| !d.is_none()).map(|d| Arg::new("d", d)).transpose()?;
        let (xs, us) = (xa.columns(&s.states)?, ua.columns(&s.inputs)?);
        let zeros = vec![0.0; nd];
        let ds = da.as_ref().map(|a| a.columns(&s.disturbances)).transpose()?;
        let count = batch_size(&[("x", xs.count()), ("u", us.count()), ("d", ds.as_ref().and_then(|r| r.count()))])?;
        let mut out = vec![0.0; n * count.unwrap_or(1)];
        py.allow_threads(|| {
            for (i, o) in out.chunks_mut(n).enumerate() {
                let di = ds.as_ref().map_or(zeros.as_slice(), |r| r.row(i));
                s.f(xs.row(i), us.row(i), di, o);
            }
        });
        Ok(match count {
            None => vec1(py, out).into_any().unbind(),
            Some(c) => mat2(py, c, n, out).into_any().unbind(),
        })
    }

    /// The error `e = φ(x, x_r)`: `(n,)` or `(N, n)` for `(n,)` or `(N, n)` inputs.
    fn error<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>, x_r: &Bound<'py, PyAny>) -> PyResult<PyObject> {
        let n = self.0.n_states();
        let (xa, ra) = (Arg::new("x", x)?, Arg::new("x_r", x_r)?);
        let (xs, rs) = (xa.columns(&self.0.states)?, ra.rows(n)?);
        let count = batch_size(&[("x", xs.count()), ("x_r", rs.count())])?;
        let mut out = vec![0.0; n * count.unwrap_or(1)];
        for (i, o) in out.chunks_mut(n).enumerate() {
            self.0.error(xs.row(i), rs.row(i), o);
        }
        Ok(match count {
            None => vec1(py, out).into_any().unbind(),
            Some(c) => mat2(py, c, n, out).into_any().unbind(),
        })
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
        crate::json::to_python(py, &f.to_json())
    }

    /// Pickling: rebuilt from the spec's TOML text.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String,))> {
        let ctor = slf.py().get_type::<System>().getattr("from_toml")?.unbind();
        Ok((ctor, (slf.get().to_toml(),)))
    }

    fn __repr__(&self) -> String {
        format!("System({:?}, states={:?}, inputs={:?})", self.0.name, self.0.states, self.0.inputs)
    }
}
