//! `funnelgen.synthesize`: synthesis from Python, with the spec's `[synthesis]` table overridden
//! by keyword arguments, a progress callback per SDP, Ctrl-C, and a result object.

use crate::error::{err, fail};
use crate::generator::FunnelGenerator;
use crate::interrupt::interruptible;
use crate::system::System;
use funnel_core::CancelFlag;
use funnel_synth::{ProgressEvent, SdpRecord as CoreRecord, SynthesisOptions, SynthesisSpec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::HashMap;
use std::sync::Mutex;

/// One SDP of a synthesis, as its log line.
#[pyclass(module = "funnelgen", name = "SdpRecord", frozen, get_all)]
#[derive(Clone)]
pub(crate) struct SdpRecord {
    /// Position in the synthesis's sequence of SDPs, from 0.
    index: usize,
    /// `controller` (K̂ step), `lyapunov` (V̂ step), `margin` (the certificate's re-solve) or
    /// `shape` (scoring a candidate shape of V̂).
    step: String,
    /// Region scale `p` of the attempt.
    p: f64,
    /// Alternation round.
    iteration: u32,
    /// `γ` of `dV̂/dt ≤ γ` on the level set, `None` when the solve failed.
    gamma: Option<f64>,
    /// The solver's status.
    status: String,
    /// Whether the solution passed the certificate check.
    certified: bool,
    /// Assembly, solve and check, seconds.
    seconds: f64,
    /// Interior-point iterations.
    solver_iterations: u32,
    /// Rows of the conic problem.
    rows: usize,
    /// Columns (decision variables) of the conic problem.
    columns: usize,
    /// Non-zeros of its constraint matrix.
    nnz: usize,
    /// Order of its largest Gram block.
    largest_gram: usize,
}

impl SdpRecord {
    fn new(index: usize, r: &CoreRecord) -> Self {
        Self {
            index,
            step: step_name(&r.step).to_string(),
            p: r.p,
            iteration: r.iteration,
            gamma: r.gamma,
            status: r.status.clone(),
            certified: r.certified,
            seconds: r.time.as_secs_f64(),
            solver_iterations: r.iterations,
            rows: r.sizes.rows,
            columns: r.sizes.columns,
            nnz: r.sizes.nnz,
            largest_gram: r.sizes.gram_orders.iter().copied().max().unwrap_or(0),
        }
    }
}

fn step_name(s: &funnel_synth::StepKind) -> &'static str {
    use funnel_synth::StepKind::*;
    match s {
        Controller => "controller",
        Lyapunov => "lyapunov",
        Margin => "margin",
        Shape => "shape",
    }
}

#[pymethods]
impl SdpRecord {
    fn __repr__(&self) -> String {
        let g = self.gamma.map_or_else(|| "None".to_string(), |g| format!("{g:+.4e}"));
        format!(
            "SdpRecord(index={}, step={:?}, p={:.4}, iteration={}, gamma={g}, status={:?}, certified={}, seconds={:.3})",
            self.index, self.step, self.p, self.iteration, self.status, self.certified, self.seconds
        )
    }
}

/// What a synthesis found.
#[pyclass(module = "funnelgen", name = "SynthesisResult", frozen, get_all)]
pub(crate) struct SynthesisResult {
    /// The certified generator, or `None` when no region scale certified.
    generator: Option<Py<FunnelGenerator>>,
    /// The largest certified region scale `p`.
    p_certified: Option<f64>,
    /// The smallest failed `p`: `[p_certified, p_failed]` brackets the best `p`.
    p_failed: Option<f64>,
    /// The certified region `{name: (lo, hi)}`; empty without a certificate.
    region: HashMap<String, (f64, f64)>,
    /// `γ` of the certificate.
    gamma: Option<f64>,
    /// Margin of every check of the certificate, `{check: margin}`.
    margins: HashMap<String, f64>,
    /// Every SDP solved, in order.
    sdps: Vec<SdpRecord>,
    /// Wall-clock seconds, formulation included.
    seconds: f64,
    /// The system's name.
    system: String,
    /// What synthesis chose for the tuning keys the spec left out, one line each with why
    /// (docs/GUIDE.md §3, "Defaults that certify"); empty when the spec gave them all.
    chosen: Vec<String>,
    /// Without a certificate, how the attempt at the smallest `p` tried ended (an infeasible
    /// program, a stall, …); `None` when certified.
    why_uncertified: Option<String>,
}

#[pymethods]
impl SynthesisResult {
    /// True when a generator was found and its certificate passed.
    #[getter]
    fn certified(&self, py: Python<'_>) -> bool {
        self.generator.as_ref().is_some_and(|g| g.borrow(py).data.certificate.is_certified())
    }

    /// Pickling (for executors that run it in another process): rebuilt from its parts.
    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(PyObject, PyObject)> {
        let py = slf.py();
        let s = slf.get();
        let gen_json = s.generator.as_ref().map(|g| g.borrow(py).data.to_json());
        let sdps: Vec<_> = s
            .sdps
            .iter()
            .map(|r| {
                (
                    r.index,
                    r.step.clone(),
                    r.p,
                    r.iteration,
                    r.gamma,
                    r.status.clone(),
                    r.certified,
                    r.seconds,
                    (r.solver_iterations, r.rows, r.columns, r.nnz, r.largest_gram),
                )
            })
            .collect();
        let state = (
            gen_json,
            s.p_certified,
            s.p_failed,
            s.region.clone(),
            s.gamma,
            s.margins.clone(),
            sdps,
            s.seconds,
            s.system.clone(),
            s.chosen.clone(),
            s.why_uncertified.clone(),
        );
        let ctor = py.get_type::<SynthesisResult>().getattr("_from_state")?.unbind();
        Ok((ctor, (state,).into_pyobject(py)?.into_any().unbind()))
    }

    #[staticmethod]
    #[allow(clippy::type_complexity)]
    fn _from_state(
        py: Python<'_>,
        state: (
            Option<String>,
            Option<f64>,
            Option<f64>,
            HashMap<String, (f64, f64)>,
            Option<f64>,
            HashMap<String, f64>,
            Vec<(usize, String, f64, u32, Option<f64>, String, bool, f64, (u32, usize, usize, usize, usize))>,
            f64,
            String,
            Vec<String>,
            Option<String>,
        ),
    ) -> PyResult<Self> {
        let (gen_json, p_certified, p_failed, region, gamma, margins, sdps, seconds, system, chosen, why_uncertified) =
            state;
        let generator = match gen_json {
            Some(j) => {
                Some(Py::new(py, FunnelGenerator::wrap(funnel_core::FunnelGenerator::from_json(&j).map_err(err)?)?)?)
            }
            None => None,
        };
        let sdps = sdps
            .into_iter()
            .map(|(index, step, p, iteration, gamma, status, certified, seconds, (it, rows, columns, nnz, g))| {
                SdpRecord {
                    index,
                    step,
                    p,
                    iteration,
                    gamma,
                    status,
                    certified,
                    seconds,
                    solver_iterations: it,
                    rows,
                    columns,
                    nnz,
                    largest_gram: g,
                }
            })
            .collect();
        Ok(Self {
            generator,
            p_certified,
            p_failed,
            region,
            gamma,
            margins,
            sdps,
            seconds,
            system,
            chosen,
            why_uncertified,
        })
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let show = |p: Option<f64>| p.map_or_else(|| "None".into(), |p| format!("{p:.4}"));
        format!(
            "SynthesisResult(system={:?}, certified={}, p_certified={}, p_failed={}, sdps={}, seconds={:.2})",
            self.system,
            self.certified(py),
            show(self.p_certified),
            show(self.p_failed),
            self.sdps.len(),
            self.seconds
        )
    }
}

/// The spec's `[synthesis]` table with the keyword arguments laid over it, key by key: a value
/// given here replaces the spec's value of that key (tables are replaced whole, not merged).
fn synthesis_table(system: &funnel_core::System, options: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    let mut table = system.spec.extra.get("synthesis").and_then(|v| v.as_table()).cloned().unwrap_or_default();
    let Some(options) = options else {
        if table.is_empty() {
            return Err(fail("the spec has no [synthesis] table and no synthesis options were given"));
        }
        return Ok(table);
    };
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        let json = crate::json::from_python(&format!("synthesis option `{key}`"), &v)?;
        let value = toml::Value::try_from(&json)
            .map_err(|e| fail(format!("synthesis option `{key}`: {e} (None has no TOML form)")))?;
        table.insert(key, value);
    }
    Ok(table)
}

/// Synthesises a funnel generator (as `funnel synth`, docs/GUIDE.md §3): bisection over the
/// region scale `p`, alternation of the K̂ and V̂ steps, the shape search, the certificate
/// check. Keyword arguments override the keys of the spec's `[synthesis]` table (the same
/// names and values as the TOML: `tracking={"theta": (-0.1, 0.1)}`, `degree_k=1`, …; an
/// unknown key is refused with a suggestion). `progress`, if given, is called with each
/// SDP's `SdpRecord` as it finishes; an exception it raises stops the synthesis and is
/// re-raised. Runs without holding the GIL; Ctrl-C stops it within one SDP, raises
/// `KeyboardInterrupt` and writes nothing. `threads` (1 to 8, default 1) region scales are
/// tried per bisection round, one thread each (docs/GUIDE.md §3, "Speed").
#[pyfunction]
#[pyo3(signature = (system, *, progress = None, threads = 1, **options))]
pub(crate) fn synthesize(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    progress: Option<PyObject>,
    threads: i64,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<SynthesisResult> {
    if !(1..=funnel_synth::MAX_THREADS as i64).contains(&threads) {
        return Err(fail(format!(
            "threads = {threads}: give 1 to {} (region scales tried at once)",
            funnel_synth::MAX_THREADS
        )));
    }
    let system = system.downcast::<System>().map_err(|_| {
        fail(format!(
            "system must be a funnelgen.System (System.load, System.from_toml), got {}",
            crate::args::type_name(system)
        ))
    })?;
    let sys = &system.get().0;
    if let Some(p) = progress.as_ref().filter(|p| !p.bind(py).is_callable()) {
        return Err(fail(format!("progress must be callable, got {}", crate::args::type_name(p.bind(py)))));
    }
    let table = synthesis_table(sys, options)?;
    let spec = SynthesisSpec::from_table(sys, &table).map_err(err)?;
    let cancel = CancelFlag::new();
    let opts = SynthesisOptions { cancel: Some(cancel.clone()), threads: Some(threads as usize), ..Default::default() };
    // The callback runs on the worker thread, taking the GIL for the call only.
    let callback_error: Mutex<Option<PyErr>> = Mutex::new(None);
    let mut count = 0usize;
    let mut on_event = |ev: &ProgressEvent| {
        let (Some(cb), ProgressEvent::Sdp(r)) = (progress.as_ref(), ev) else { return };
        let rec = SdpRecord::new(count, r);
        count += 1;
        let failed = Python::with_gil(|py| cb.call1(py, (rec,)).err());
        if let Some(e) = failed {
            cancel.cancel();
            callback_error.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
        }
    };
    let r = interruptible(py, &cancel, || funnel_synth::synthesize(sys, &spec, &opts, &mut on_event))?;
    if let Some(e) = callback_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let r = r.map_err(err)?;
    let gamma = r.generator.as_ref().and_then(|g| g.certificate.gamma);
    let why_uncertified = r.why_uncertified().map(str::to_string);
    let generator = r.generator.map(|g| FunnelGenerator::wrap(g).and_then(|g| Py::new(py, g))).transpose()?;
    let region = r
        .region
        .as_ref()
        .map(|b| b.iter().map(|(n, iv)| (n.to_string(), (iv.lo, iv.hi))).collect())
        .unwrap_or_default();
    Ok(SynthesisResult {
        generator,
        p_certified: r.p_certified,
        p_failed: r.p_failed,
        region,
        gamma,
        margins: r.margins.iter().cloned().collect(),
        sdps: r.sdps.iter().enumerate().map(|(i, s)| SdpRecord::new(i, s)).collect(),
        seconds: r.total_time.as_secs_f64(),
        system: sys.name.clone(),
        chosen: r.choices.clone(),
        why_uncertified,
    })
}
