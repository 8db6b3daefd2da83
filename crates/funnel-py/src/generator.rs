//! `funnelgen.FunnelGenerator`: a generator file in memory, its funnel and controller evaluated
//! on numpy batches, and its Monte Carlo check.

use crate::args;
use crate::arrays::{batch_size, mat2, vec1, Arg, Rows};
use crate::error::{err, fail};
use crate::interrupt::interruptible;
use crate::polynomial::Polynomial;
use crate::system::System;
use funnel_core::{CancelFlag, FunnelEvaluator, FunnelGenerator as CoreGenerator, System as CoreSystem, VerifyOptions};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;
use std::collections::HashMap;

/// Batches at least this large are split over the machine's cores.
const PARALLEL_BATCH: usize = 1 << 16;

/// A certified funnel generator read from a `funnelgen.generator/1` file.
#[pyclass(module = "funnelgen", name = "FunnelGenerator", frozen)]
pub(crate) struct FunnelGenerator {
    pub(crate) data: CoreGenerator,
    eval: FunnelEvaluator,
    /// The system of the generator's embedded spec (for `contains` and `verify`).
    system: CoreSystem,
}

impl FunnelGenerator {
    pub(crate) fn wrap(data: CoreGenerator) -> PyResult<Self> {
        let eval = data.evaluator().map_err(err)?;
        let system = data.system().map_err(err)?;
        Ok(Self { data, eval, system })
    }

    /// One shell of this generator at `level` for the references in `bx` (`Err`: the reason
    /// none certified); refuses an uncertified generator.
    fn certify_shell(
        &self,
        py: Python<'_>,
        level: f64,
        bx: &funnel_core::NamedBox,
    ) -> PyResult<Result<funnel_core::ShellRate, String>> {
        if !self.data.certificate.is_certified() {
            return Err(fail("the generator is not certified; a shell of an uncertified funnel proves nothing"));
        }
        let spec = funnel_synth::SynthesisSpec::from_system(&self.system).map_err(err)?;
        let r = py
            .allow_threads(|| {
                funnel_synth::shell::certify_shell(
                    &self.system,
                    &spec,
                    &self.data,
                    level,
                    bx,
                    &funnel_sos::SosSettings::default(),
                )
            })
            .map_err(err)?;
        Ok(r.shell.ok_or(r.reason))
    }

    /// The rows of `e` (width: errors), `x_r` (reference states) and `t`, and the batch size.
    fn points<'a>(
        &self,
        e: &'a Arg<'_>,
        xr: &'a Arg<'_>,
        t: &'a Arg<'_>,
    ) -> PyResult<(Rows<'a>, Rows<'a>, Rows<'a>, Option<usize>)> {
        let es = e.columns(&self.data.error_vars)?;
        let rs = xr.columns(&self.data.ref_state_vars)?;
        let ts = t.times()?;
        let n = batch_size(&[(e.name(), es.count()), (xr.name(), rs.count()), ("t", ts.count())])?;
        Ok((es, rs, ts, n))
    }

    /// `f(evaluator, t, e, x_r)` at every point of `(e, x_r, t)` (rows checked and broadcast as
    /// for `value`), without the GIL: a Python scalar for one point, an `(N,)` array for a
    /// batch.
    fn at_points<'py, T>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        x_r: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
        f: impl Fn(&FunnelEvaluator, f64, &[f64], &[f64]) -> funnel_core::Result<T> + Sync,
    ) -> PyResult<PyObject>
    where
        T: numpy::Element + IntoPyObject<'py> + Copy + Default + Send,
    {
        let (ea, ra, ta) = (Arg::new("e", e)?, Arg::new("x_r", x_r)?, time_arg(py, t)?);
        let (es, rs, ts, n) = self.points(&ea, &ra, &ta)?;
        let mut out = vec![T::default(); n.unwrap_or(1)];
        py.allow_threads(|| {
            fill(&mut out, |i| f(&self.eval, ts.row(i)[0], es.row(i), rs.row(i)).map_err(|e| e.to_string()))
        })
        .map_err(fail)?;
        scalar_or_array(py, n, out)
    }
}

/// Fills `out[i] = f(i)` for every point, on every core for a large batch. The GIL is released
/// by the caller.
fn fill<T: Send + Copy + Default>(out: &mut [T], f: impl Fn(usize) -> Result<T, String> + Sync) -> Result<(), String> {
    let threads =
        if out.len() >= PARALLEL_BATCH { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { 1 };
    let chunk = out.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(chunk)
            .enumerate()
            .map(|(c, part)| {
                let f = &f;
                s.spawn(move || {
                    for (j, o) in part.iter_mut().enumerate() {
                        *o = f(c * chunk + j)?;
                    }
                    Ok(())
                })
            })
            .collect();
        handles.into_iter().try_for_each(|h| h.join().unwrap_or_else(|_| Err("an evaluation thread panicked".into())))
    })
}

/// A scalar for a single point, an `(N,)` array for a batch.
fn scalar_or_array<'py, T: numpy::Element + IntoPyObject<'py> + Copy>(
    py: Python<'py>,
    n: Option<usize>,
    out: Vec<T>,
) -> PyResult<PyObject> {
    Ok(match n {
        None => out[0].into_py_any(py)?,
        Some(_) => PyArray1::from_vec(py, out).into_any().unbind(),
    })
}

#[pymethods]
impl FunnelGenerator {
    /// Reads a generator file (`path`: a str or an os.PathLike).
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::wrap(CoreGenerator::load(&args::path("path", path)?).map_err(err)?)
    }

    /// Reads a generator from its JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::wrap(CoreGenerator::from_json(text).map_err(err)?)
    }

    /// The JSON text (the `funnelgen.generator/1` file).
    fn to_json(&self) -> String {
        self.data.to_json()
    }

    /// Writes the generator file, atomically: on any failure an existing file is left intact.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        self.data.save(&args::path("path", path)?).map_err(err)
    }

    /// The generator's name.
    #[getter]
    fn name(&self) -> String {
        self.data.name.clone()
    }

    /// The name of the system it was computed for.
    #[getter]
    fn system_name(&self) -> String {
        self.data.system.name.clone()
    }

    /// The system it was computed for, from the spec the file embeds.
    fn system(&self) -> System {
        System(self.system.clone())
    }

    /// Error variable names (the columns of `e`).
    #[getter]
    fn error_vars(&self) -> Vec<String> {
        self.data.error_vars.clone()
    }

    /// The true system's state variable names (the columns of `x`; a scene's `coords` name them).
    #[getter]
    fn state_vars(&self) -> Vec<String> {
        self.data.state_vars.clone()
    }

    /// Reference state variable names (the columns of `x_r`).
    #[getter]
    fn ref_state_vars(&self) -> Vec<String> {
        self.data.ref_state_vars.clone()
    }

    /// Reference input variable names (the columns of `u_r`).
    #[getter]
    fn ref_input_vars(&self) -> Vec<String> {
        self.data.ref_input_vars.clone()
    }

    /// The level β of the funnel `V̂ ≤ β`.
    #[getter]
    fn beta(&self) -> f64 {
        self.data.beta
    }

    /// True when `project` and `world_ellipse` are exact (`V̂` quadratic in the errors);
    /// false for a quartic `V̂`, whose cross-sections are those of a proved outer ellipse.
    #[getter]
    fn projection_is_exact(&self) -> bool {
        self.eval.projection_is_exact()
    }

    /// True only if the certificate check passed (every SOS margin positive, γ < 0) and the
    /// Monte Carlo check, if it ran, saw no escape.
    #[getter]
    fn certified(&self) -> bool {
        self.data.certificate.is_certified()
    }

    /// The admissible region `{name: (lo, hi)}` (its hull over time for a time-varying one).
    #[getter]
    fn region(&self) -> HashMap<String, (f64, f64)> {
        self.data.region.hull().iter().map(|(n, iv)| (n.to_string(), (iv.lo, iv.hi))).collect()
    }

    /// The certificate as a dict: solver, statuses, γ, the SOS check and its margins, the
    /// Monte Carlo result.
    #[getter]
    fn certificate(&self, py: Python<'_>) -> PyResult<PyObject> {
        crate::json::to_python(py, &serde_json::to_value(&self.data.certificate).map_err(err)?)
    }

    /// `V̂(t, e, x_r)` as a polynomial.
    #[getter]
    fn v(&self) -> Polynomial {
        Polynomial(self.data.v.clone())
    }

    /// `K̂(t, e, x_r, u_r)`, one polynomial per input.
    #[getter]
    fn k(&self) -> Vec<Polynomial> {
        self.data.k.iter().cloned().map(Polynomial).collect()
    }

    /// `V̂(t, e, x_r)`. `e` is `(n_e,)` or `(N, n_e)`, `x_r` `(n_r,)` or `(N, n_r)`, `t` a
    /// number or `(N,)`; single rows are broadcast. A float for one point, `(N,)` for a batch.
    #[pyo3(signature = (e, x_r, t = None))]
    fn value<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        x_r: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyObject> {
        self.at_points(py, e, x_r, t, |ev, t, e, xr| ev.value(t, e, xr))
    }

    /// True where the error lies in the funnel: `V̂(t, e, x_r) ≤ β`. Shapes as for `value`.
    #[pyo3(signature = (e, x_r, t = None))]
    fn contains_error<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        x_r: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyObject> {
        self.at_points(py, e, x_r, t, |ev, t, e, xr| ev.contains_error(t, e, xr))
    }

    /// True where the true state `x` lies in the funnel around the reference state `x_r`:
    /// `V̂(t, φ(x, x_r), x_r) ≤ β` with the system's error map `φ`. `x` and `x_r` are `(n,)`
    /// or `(N, n)` (`n` states), `t` a number or `(N,)`.
    #[pyo3(signature = (x, x_r, t = None))]
    fn contains<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        x_r: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyObject> {
        let n_x = self.system.n_states();
        let (xa, ra, ta) = (Arg::new("x", x)?, Arg::new("x_r", x_r)?, time_arg(py, t)?);
        let states = &self.system.states;
        let (xs, rs, ts) = (xa.columns(states)?, ra.rows(n_x)?, ta.times()?);
        let n = batch_size(&[("x", xs.count()), ("x_r", rs.count()), ("t", ts.count())])?;
        let mut out = vec![false; n.unwrap_or(1)];
        py.allow_threads(|| {
            fill(&mut out, |i| {
                self.eval.contains_state(&self.system, ts.row(i)[0], xs.row(i), rs.row(i)).map_err(|e| e.to_string())
            })
        })
        .map_err(fail)?;
        scalar_or_array(py, n, out)
    }

    /// The input `u = K̂(t, e, x_r, u_r)`: `(m,)` for one point, `(N, m)` for a batch.
    #[pyo3(signature = (e, x_r, u_r, t = None))]
    fn feedback<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        x_r: &Bound<'py, PyAny>,
        u_r: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyObject> {
        let (ea, ra, ua, ta) = (Arg::new("e", e)?, Arg::new("x_r", x_r)?, Arg::new("u_r", u_r)?, time_arg(py, t)?);
        let (es, rs, ts, n) = self.points(&ea, &ra, &ta)?;
        let us = ua.columns(&self.data.ref_input_vars)?;
        let n = batch_size(&[("e", n), ("u_r", us.count())])?;
        let m = self.eval.num_inputs();
        let mut out = vec![0.0; m * n.unwrap_or(1)];
        py.allow_threads(|| -> Result<(), String> {
            for (i, o) in out.chunks_mut(m.max(1)).enumerate() {
                self.eval.feedback(ts.row(i)[0], es.row(i), rs.row(i), us.row(i), o).map_err(|e| e.to_string())?;
            }
            Ok(())
        })
        .map_err(fail)?;
        Ok(match n {
            None => vec1(py, out).into_any().unbind(),
            Some(c) => mat2(py, c, m, out).into_any().unbind(),
        })
    }

    /// The funnel's cross-section at `(t, x_r)` projected on the error coordinates `coords`
    /// (indices into `error_vars`): `(centre (k,), shape (k, k))` of the ellipse
    /// `{c + y : yᵀ shape⁻¹ y ≤ 1}`, exact for `V̂` quadratic in `e`; for a quartic `V̂` the
    /// same projection of a proved outer ellipse of the funnel (see `projection_is_exact`).
    #[pyo3(signature = (x_r, coords, t = 0.0))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        x_r: &Bound<'py, PyAny>,
        coords: Vec<usize>,
        t: f64,
    ) -> PyResult<(PyObject, PyObject)> {
        let ra = Arg::new("x_r", x_r)?;
        let xr = ra.vector(self.data.ref_state_vars.len())?;
        let el = self.eval.project(t, &xr, &coords).map_err(err)?;
        Ok(ellipse(py, &el))
    }

    /// The cross-section in world coordinates of the states `states` (e.g. `[0, 1]`, the
    /// position): `(centre, shape)` as for `project`, through the system's error map.
    #[pyo3(signature = (x_r, states, t = 0.0))]
    fn world_ellipse<'py>(
        &self,
        py: Python<'py>,
        x_r: &Bound<'py, PyAny>,
        states: Vec<usize>,
        t: f64,
    ) -> PyResult<(PyObject, PyObject)> {
        let ra = Arg::new("x_r", x_r)?;
        let xr = ra.vector(self.system.n_states())?;
        let el = self.eval.world_ellipse(&self.system, t, &xr, &states).map_err(err)?;
        Ok(ellipse(py, &el))
    }

    /// The Monte Carlo check on the true system (as `funnel verify`, docs/GUIDE.md §4):
    /// `trials` closed-loop runs from the funnel's boundary under worst-case and random
    /// disturbances. Returns a `VerifyReport`, whose `generator` has the result recorded in
    /// its certificate. Runs without holding the GIL; Ctrl-C stops it between runs and raises
    /// `KeyboardInterrupt`.
    #[pyo3(signature = (trials = None, seed = None, duration = None))]
    fn verify(
        &self,
        py: Python<'_>,
        trials: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        duration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<VerifyReport> {
        let trials = args::or_default("trials", trials, 1000, args::uint)?;
        let seed = args::or_default("seed", seed, 1, args::uint)?;
        let duration = args::or_default("duration", duration, 3.0, args::float)?;
        let cancel = CancelFlag::new();
        let opts = VerifyOptions { trials, seed, duration, cancel: Some(cancel.clone()), ..VerifyOptions::default() };
        // Recorded as `funnel verify` records it: a sealed generator is sealed again over the
        // new result (its seal checked first), so the copy it returns still loads as certified.
        let mut recorded = self.data.clone();
        let r = interruptible(py, &cancel, || funnel_core::verify_and_record(&mut recorded, &self.system, &opts))?
            .map_err(err)?;
        Ok(VerifyReport {
            trials: r.result.trials,
            funnel_escapes: r.result.funnel_escapes,
            tracking_escapes: r.result.tracking_escapes,
            max_level: r.result.max_level,
            seconds: r.seconds,
            generator: Py::new(py, FunnelGenerator::wrap(recorded)?)?,
        })
    }

    /// A copy with one more certified shell decrease (as `funnel dwell`, docs/GUIDE.md §5):
    /// `dV̂/dt ≤ −r·β` on `level·β ≤ V̂ ≤ β` for the references in the generator's region and in
    /// `box` (a dict `{"theta_r": (-0.1, 0.1), …}` over reference variables; `None`: the whole
    /// region). The shells give the dwell times that make switching back between generators
    /// sound (`optimize`, `Plan.check`). Raises `FunnelError` with the reason when no positive
    /// rate is certified at that level (the error's steady offset reaches it: raise the level
    /// or shrink the box), for a level outside (0, 1), a box over another variable, a
    /// time-varying or uncertified generator. Runs without holding the GIL (one SDP, well under
    /// a second for the pendulum).
    #[pyo3(signature = (level, r#box = None))]
    fn with_shell(&self, py: Python<'_>, level: &Bound<'_, PyAny>, r#box: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let level = args::float("level", level)?;
        let bx = shell_box(r#box)?;
        let shell = self
            .certify_shell(py, level, &bx)?
            .map_err(|reason| fail(format!("no shell certified at level {level}: {reason}")))?;
        let mut data = self.data.clone();
        data.add_shell(shell).map_err(err)?;
        Self::wrap(data)
    }

    /// A copy with the ladder of shells that switching from this generator into `others` (a
    /// generator or a list of them) needs, as `funnel dwell --into` (docs/GUIDE.md §5): `rungs`
    /// levels from 0.95 down to 3 % below the level from which this funnel fits inside each
    /// other's (`(1 − 2·10⁻⁹)/ρ²`, at the other's best clock), for the references in `box` (as
    /// in `with_shell`). Unchanged when this funnel fits whole inside every other. Raises
    /// `FunnelError` when the lowest rung — the one the switch needs — does not certify (with
    /// the reason), for generators of another system, and as `with_shell`. Runs without
    /// holding the GIL (`rungs` SDPs, about 0.2–0.8 s each for the pendulum).
    #[pyo3(signature = (others, r#box = None, rungs = 12))]
    fn with_shells_into(
        &self,
        py: Python<'_>,
        others: &Bound<'_, PyAny>,
        r#box: Option<&Bound<'_, PyAny>>,
        rungs: usize,
    ) -> PyResult<Self> {
        let others: Vec<CoreGenerator> = if let Ok(one) = others.downcast::<FunnelGenerator>() {
            vec![one.get().data.clone()]
        } else {
            let list = others.try_iter().map_err(|_| {
                fail(format!("others must be a FunnelGenerator or a list of them, got {}", args::type_name(others)))
            })?;
            let mut out = Vec::new();
            for item in list {
                let item = item?;
                let g = item.downcast::<FunnelGenerator>().map_err(|_| {
                    fail(format!("others must hold FunnelGenerator objects, got {}", args::type_name(&item)))
                })?;
                out.push(g.get().data.clone());
            }
            out
        };
        if rungs == 0 {
            return Err(fail("rungs must be at least 1"));
        }
        if !self.data.certificate.is_certified() {
            return Err(fail("the generator is not certified; a shell of an uncertified funnel proves nothing"));
        }
        let bx = shell_box(r#box)?;
        let into = funnel_rrt::shell_ladder::ladder_into(&self.data, &others, &bx, rungs).map_err(err)?;
        let mut data = self.data.clone();
        let last = into.levels.len().saturating_sub(1);
        for (k, &level) in into.levels.iter().enumerate() {
            match self.certify_shell(py, level, &bx)? {
                Ok(shell) => data.add_shell(shell).map_err(err)?,
                Err(reason) if k == last => {
                    return Err(fail(format!(
                        "the switch into generator {} needs V̂/β ≤ {:.4}; its lowest shell, at level {level:.4}, did not certify: {reason}",
                        into.worst, into.switch.level
                    )))
                }
                // A rung above the lowest only shortens the dwell: without it the switch is
                // still sound, just slower.
                Err(_) => {}
            }
        }
        Self::wrap(data)
    }

    /// Re-verifies the generator's proof without a solver, as `funnel check` does: the seal (an
    /// edited field is named), then every condition re-derived from the embedded spec and this
    /// generator's V̂/β, K̂, region and shells, checked rigorously at the stored points. Returns
    /// a dict (`passed`, `programs`, `conditions`, `min_margin`, `seconds`) when it passes;
    /// raises `FunnelError` naming the first obligation that fails. Runs without the GIL.
    fn check(&self, py: Python<'_>) -> PyResult<PyObject> {
        let r =
            py.allow_threads(|| funnel_synth::proof::check_generator(&self.data)).map_err(|e| fail(e.to_string()))?;
        let d = pyo3::types::PyDict::new(py);
        d.set_item("passed", true)?;
        d.set_item("programs", r.programs)?;
        d.set_item("conditions", r.conditions.len())?;
        d.set_item("min_margin", r.min_margin())?;
        d.set_item("seconds", r.time.as_secs_f64())?;
        Ok(d.into_any().unbind())
    }

    /// Pickling: rebuilt from the JSON text.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, (String,))> {
        let ctor = slf.py().get_type::<FunnelGenerator>().getattr("from_json")?.unbind();
        Ok((ctor, (slf.get().to_json(),)))
    }

    fn __repr__(&self) -> String {
        format!(
            "FunnelGenerator(name={:?}, system={:?}, errors={:?}, certified={})",
            self.data.name,
            self.data.system.name,
            self.data.error_vars,
            self.data.certificate.is_certified()
        )
    }
}

/// `t` defaults to 0.
/// A shell's box from Python: `None` (the whole region) or a dict `{name: (lo, hi)}`.
fn shell_box(b: Option<&Bound<'_, PyAny>>) -> PyResult<funnel_core::NamedBox> {
    let mut bx = funnel_core::NamedBox::new();
    if let Some(b) = b.filter(|b| !b.is_none()) {
        let d = b
            .downcast::<pyo3::types::PyDict>()
            .map_err(|_| fail(format!("box must be a dict {{name: (lo, hi)}}, got {}", args::type_name(b))))?;
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| fail(format!("box keys must be variable names, got {}", args::type_name(&k))))?;
            let (lo, hi): (Bound<'_, PyAny>, Bound<'_, PyAny>) = v
                .extract()
                .map_err(|_| fail(format!("box[{name:?}] must be a pair (lo, hi), got {}", args::type_name(&v))))?;
            let (lo, hi) =
                (args::float(&format!("box[{name:?}][0]"), &lo)?, args::float(&format!("box[{name:?}][1]"), &hi)?);
            bx = bx.with(&name, lo, hi).map_err(err)?;
        }
    }
    Ok(bx)
}

fn time_arg<'py>(py: Python<'py>, t: Option<&Bound<'py, PyAny>>) -> PyResult<Arg<'py>> {
    match t {
        Some(t) => Arg::new("t", t),
        None => Arg::new("t", &0.0f64.into_pyobject(py)?.into_any()),
    }
}

fn ellipse(py: Python<'_>, el: &funnel_core::Ellipsoid) -> (PyObject, PyObject) {
    let k = el.center.len();
    let centre = vec1(py, el.center.iter().copied().collect()).into_any().unbind();
    let shape =
        mat2(py, k, k, (0..k).flat_map(|i| (0..k).map(move |j| (i, j))).map(|(i, j)| el.shape[(i, j)]).collect());
    (centre, shape.into_any().unbind())
}

/// The result of `FunnelGenerator.verify`.
#[pyclass(module = "funnelgen", name = "VerifyReport", frozen, get_all)]
pub(crate) struct VerifyReport {
    /// Closed-loop runs simulated.
    trials: u64,
    /// Runs whose state left the funnel.
    funnel_escapes: u64,
    /// Runs whose error left the tracking box.
    tracking_escapes: u64,
    /// Largest `V̂/β` seen.
    max_level: f64,
    /// Wall-clock seconds.
    seconds: f64,
    /// The generator with this result recorded in its certificate.
    generator: Py<FunnelGenerator>,
}

#[pymethods]
impl VerifyReport {
    /// True when no run left the funnel or the tracking box.
    #[getter]
    fn passed(&self) -> bool {
        self.funnel_escapes == 0 && self.tracking_escapes == 0
    }

    fn __repr__(&self) -> String {
        format!(
            "VerifyReport(trials={}, funnel_escapes={}, tracking_escapes={}, max_level={:.4}, seconds={:.2})",
            self.trials, self.funnel_escapes, self.tracking_escapes, self.max_level, self.seconds
        )
    }
}

/// The generator check of `Plan.check` (`funnel check-plan`'s): every generator a plan uses is
/// re-proved.
pub(crate) fn proof_check(g: &CoreGenerator) -> Result<(), String> {
    funnel_synth::proof::check_generator(g).map(|_| ()).map_err(|e| e.to_string())
}
