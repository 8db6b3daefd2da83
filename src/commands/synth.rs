//! `funnel synth`: funnel-generator synthesis from a spec's `[synthesis]` table.
//!
//! Exit codes: 0 certified (generator written); 3 no certificate at any region scale `p`
//! (nothing written; the message gives the best bracket); 1 other errors.
//!
//! The output path is checked before the synthesis starts ([`crate::args::check_output`]), the
//! SDP sizes are estimated and announced (and refused past the spec's limits) before they are
//! built, and progress goes to stderr: a spinner on a terminal, plain lines elsewhere — one
//! per region scale tried and a heartbeat at least every [`HEARTBEAT`].

use anyhow::{Context, Result};
use clap::Args;
use funnel_core::{FunnelGenerator, System};
use funnel_synth::{synthesize, ProgressEvent, SynthesisOptions, SynthesisResult, SynthesisSpec};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Longest silence on a stderr that is not a terminal while work goes on (a log file, CI).
pub(crate) const HEARTBEAT: Duration = Duration::from_secs(5);

/// Plain progress lines for a stderr that is not a terminal: [`Heartbeat::line`] prints at
/// once; a thread repeats the latest status when nothing was printed for [`HEARTBEAT`] (one SDP
/// or one batch of runs may take longer than that).
pub(crate) struct Heartbeat {
    shared: Arc<(Mutex<HeartbeatState>, Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

struct HeartbeatState {
    status: String,
    last_line: Instant,
    done: bool,
}

impl Heartbeat {
    /// Starts the heartbeat thread; `status` is what it prints until [`Heartbeat::status`]
    /// changes it.
    pub(crate) fn start(status: &str) -> Heartbeat {
        let start = Instant::now();
        let state = HeartbeatState { status: status.to_string(), last_line: start, done: false };
        let shared = Arc::new((Mutex::new(state), Condvar::new()));
        let theirs = shared.clone();
        let thread = std::thread::spawn(move || {
            let (lock, cv) = &*theirs;
            let Ok(mut st) = lock.lock() else { return };
            while !st.done {
                let wait = HEARTBEAT.saturating_sub(st.last_line.elapsed()).max(Duration::from_millis(50));
                st = match cv.wait_timeout(st, wait) {
                    Ok((g, _)) => g,
                    Err(_) => return,
                };
                if !st.done && st.last_line.elapsed() >= HEARTBEAT {
                    eprintln!("[{:>6.1} s] working: {}", start.elapsed().as_secs_f64(), st.status);
                    st.last_line = Instant::now();
                }
            }
        });
        Heartbeat { shared, thread: Some(thread) }
    }

    /// Prints `text` as a line now.
    pub(crate) fn line(&self, text: &str) {
        eprintln!("{text}");
        if let Ok(mut st) = self.shared.0.lock() {
            st.last_line = Instant::now();
        }
    }

    /// Replaces the status the heartbeat repeats.
    pub(crate) fn status(&self, text: String) {
        if let Ok(mut st) = self.shared.0.lock() {
            st.status = text;
        }
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        if let Ok(mut st) = self.shared.0.lock() {
            st.done = true;
        }
        self.shared.1.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Exit code when no certificate exists at any `p`.
pub(crate) const NO_CERTIFICATE: u8 = 3;

/// Arguments of `funnel synth`.
#[derive(Args)]
pub(crate) struct SynthArgs {
    /// A TOML spec with a synthesis table (or a built-in system name).
    pub spec: String,
    /// Where to write the generator JSON (funnelgen.generator/1).
    #[arg(short, long, value_name = "GEN.json")]
    pub output: PathBuf,
    /// Print the summary as JSON on stdout (progress still goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Print every SDP as a line on stderr instead of a progress bar.
    #[arg(long)]
    pub verbose: bool,
    /// Region scales tried at once, one thread each, at most 8 (default 1: the plain
    /// bisection, the fewest SDPs where each region scale builds on the last).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=64))]
    pub threads: Option<u16>,
    /// The folder the generator files of `[synthesis].contains` are read from (default: the
    /// spec's folder).
    #[arg(long, value_name = "DIR")]
    pub generators: Option<PathBuf>,
}

fn summary_json(r: &SynthesisResult, spec: &SynthesisSpec, system: &System) -> serde_json::Value {
    let region = r.region.as_ref().map(|b| {
        b.iter().map(|(n, iv)| (n.to_string(), serde_json::json!([iv.lo, iv.hi]))).collect::<serde_json::Map<_, _>>()
    });
    serde_json::json!({
        "certified": r.generator.is_some(),
        "frame": super::frame_text(system),
        "p_certified": r.p_certified,
        "p_failed": r.p_failed,
        "p_max": spec.p_max,
        "region": region,
        "sdps": r.sdps.len(),
        "total_time_s": r.total_time.as_secs_f64(),
        "bisection_capped": r.bisection_capped,
        "size_estimate": {
            "largest_gram_order": r.size_estimate.largest_gram.0,
            "largest_gram": r.size_estimate.largest_gram.1,
            "gram_blocks": r.size_estimate.gram_blocks,
            "columns": r.size_estimate.columns,
            "memory_mib": r.size_estimate.memory_mib,
        },
        "sdp_time_s": r.sdp_time().as_secs_f64(),
        "gamma": r.generator.as_ref().and_then(|g| g.certificate.gamma),
        "chosen": r.choices,
        "margins": r.margins.iter().map(|(n, m)| serde_json::json!({"name": n, "margin": m})).collect::<Vec<_>>(),
        "sdp_records": r.sdps.iter().map(|s| serde_json::json!({
            "step": s.step.to_string(), "p": s.p, "iteration": s.iteration, "gamma": s.gamma,
            "time_ms": s.time.as_secs_f64() * 1e3, "status": s.status, "certified": s.certified,
            "psd_orders": s.sizes.psd_orders, "rows": s.sizes.rows, "columns": s.sizes.columns,
            "ipm_iterations": s.iterations,
        })).collect::<Vec<_>>(),
    })
}

/// A bound for the summary table: at most 4 decimals, no trailing zeros, no `-0`.
fn num(x: f64) -> String {
    let s = format!("{:.4}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Prints the summary table of a synthesis.
pub(crate) fn print_summary(r: &SynthesisResult, spec: &SynthesisSpec) {
    let fmt_p = |p: Option<f64>| p.map_or_else(|| "none".to_string(), |p| format!("{p:.4}"));
    outln!("synthesis summary");
    outln!(
        "  bracket of p        [{}, {}]  (p_max {:.4}, tolerance {:e})",
        fmt_p(r.p_certified),
        fmt_p(r.p_failed),
        spec.p_max,
        spec.bisection_tol
    );
    if r.bisection_capped {
        outln!(
            "  (the bisection stopped after its limit of {} halvings, before the bracket reached the tolerance)",
            funnel_synth::bisection::MAX_BISECTION_STEPS
        );
    }
    let region = r.region.clone().unwrap_or_else(|| spec.region_at(0.0));
    // Time-varying bounds print as their values at t = 0 and t = T.
    let timed = r.p_certified.map(|p| spec.region_at_t(p)).unwrap_or_default();
    let horizon = spec.horizon.unwrap_or(0.0);
    let ends = |lo: &funnel_core::TimePolynomial, hi: &funnel_core::TimePolynomial| {
        format!(
            "[{}, {}] → [{}, {}]",
            num(lo.eval(0.0)),
            num(hi.eval(0.0)),
            num(lo.eval(horizon)),
            num(hi.eval(horizon))
        )
    };
    for c in &r.choices {
        outln!("  chosen              {c}");
    }
    outln!("  {:<12} {:>22} {:>22}", "variable", "certified region", "region_max");
    if let Some(t) = spec.horizon {
        outln!("  {:<12} (a time-varying bound reads [at t = 0] → [at t = T = {}])", "", num(t));
    }
    for (i, n) in spec.ref_vars.iter().enumerate() {
        let cert = match (region.get(n), timed.iter().find(|(v, _, _)| v == n)) {
            _ if r.region.is_none() => "—".into(),
            (Some(_), Some((_, lo, hi))) if !lo.is_constant() || !hi.is_constant() => ends(lo, hi),
            (Some(iv), _) => format!("[{:.4}, {:.4}]", iv.lo, iv.hi),
            (None, _) => "unrestricted".into(),
        };
        let max = match (&spec.region_max_t[i], spec.region_max[i], spec.region_expand[i]) {
            (Some((lo, hi)), _, _) if !lo.is_constant() || !hi.is_constant() => ends(lo, hi),
            (_, Some(m), _) => format!("[{}, {}]", num(m.lo), num(m.hi)),
            (_, None, Some(_)) => "unbounded".to_string(),
            (_, None, None) => "unrestricted".to_string(),
        };
        outln!("  {n:<12} {cert:>22} {max:>22}");
    }
    let n = r.sdps.len().max(1);
    let max_sdp = r.sdps.iter().map(|s| s.time).max().unwrap_or_default();
    outln!(
        "  SDPs solved         {} in {:.2} s total ({:.2} s in SDPs; {:.0} ms mean, {:.0} ms max per SDP)",
        r.sdps.len(),
        r.total_time.as_secs_f64(),
        r.sdp_time().as_secs_f64(),
        r.sdp_time().as_secs_f64() * 1e3 / n as f64,
        max_sdp.as_secs_f64() * 1e3
    );
    if let Some(s) = r.sdps.first() {
        outln!("  SDP sizes           {}", s.sizes);
    }
    if let Some(g) = &r.generator {
        outln!("  gamma               {:.4e}", g.certificate.gamma.unwrap_or(f64::NAN));
        let min = r.margins.iter().map(|(_, m)| *m).fold(f64::INFINITY, f64::min);
        outln!("  certificate checks  {} passed, smallest margin {:.3e}", r.margins.len(), min);
        outln!("  check level         {}", check_level_text(g.certificate.sos_check_level()));
        for (name, m) in &r.margins {
            outln!("    {name:<24} {m:.3e}");
        }
    }
}

/// What a certificate's check level means, in a line.
pub(crate) fn check_level_text(level: funnel_core::generator::SosCheckLevel) -> &'static str {
    match level {
        funnel_core::generator::SosCheckLevel::Rigorous => {
            "rigorous (residuals enclosed with directed rounding, every Gram matrix proved positive definite)"
        }
        funnel_core::generator::SosCheckLevel::FloatingPoint => "floating point only (evidence, not a proof)",
    }
}

/// Synthesises with progress on stderr: an indicatif spinner on a terminal, a line per SDP
/// with `verbose`, and otherwise (a log, a pipe) a line per region scale and a [`Heartbeat`].
pub(crate) fn synthesize_with_progress(
    system: &System,
    spec: &SynthesisSpec,
    verbose: bool,
    threads: Option<usize>,
    base_dir: Option<&Path>,
) -> Result<SynthesisResult> {
    let terminal = std::io::stderr().is_terminal();
    let bar = if verbose || !terminal { ProgressBar::hidden() } else { ProgressBar::new_spinner() };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {pos} SDPs  {msg}").expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(120));
    let plain = (!verbose && !terminal).then(|| Heartbeat::start("formulating the SOS programs"));
    let mut best: Option<f64> = None;
    let mut sdps = 0usize;
    let mut progress = |ev: &ProgressEvent| {
        if verbose {
            eprintln!("{ev}");
        }
        match ev {
            ProgressEvent::Chosen(c) if !verbose => {
                for line in c {
                    let text = format!("chosen: {line}");
                    match &plain {
                        Some(h) => h.line(&text),
                        None => bar.println(text),
                    }
                }
            }
            ProgressEvent::Symmetry(_) | ProgressEvent::Planned(_) | ProgressEvent::Stage(_) if !verbose => {
                match &plain {
                    Some(h) => h.line(&ev.to_string()),
                    None => bar.println(ev.to_string()),
                }
            }
            ProgressEvent::Sdp(rec) => {
                sdps += 1;
                bar.inc(1);
                let g = rec.gamma.map_or_else(|| "—".into(), |g| format!("{g:+.3e}"));
                let b = best.map_or_else(|| "none".into(), |p| format!("{p:.4}"));
                let msg = format!(
                    "p = {:.4} {} γ = {g} ({:.0} ms) | certified so far: {b}",
                    rec.p,
                    rec.step,
                    rec.time.as_secs_f64() * 1e3
                );
                if let Some(h) = &plain {
                    h.status(format!("{sdps} SDPs solved; last: {msg}"));
                }
                bar.set_message(msg);
            }
            ProgressEvent::AttemptStarted { .. }
            | ProgressEvent::Retry { .. }
            | ProgressEvent::AttemptFinished { .. } => {
                if let ProgressEvent::AttemptFinished { p, certified: true, .. } = ev {
                    best = Some(*p);
                }
                if let Some(h) = &plain {
                    h.line(&format!("{ev} [{sdps} SDPs so far]"));
                    // The heartbeat says what runs now: after the sizes are known, the solver.
                    if let ProgressEvent::AttemptStarted { p } = ev {
                        h.status(format!("solving the SOS programs at p = {p:.4} ({sdps} SDPs solved so far)"));
                    }
                }
            }
            _ => {}
        }
    };
    let options = SynthesisOptions {
        name: Some(system.name.clone()),
        threads,
        base_dir: base_dir.map(Path::to_path_buf),
        ..Default::default()
    };
    let r = synthesize(system, spec, &options, &mut progress).context("synthesis");
    bar.finish_and_clear();
    r
}

/// The `[synthesis].contains` requirements of a certified generator `g` checked again by the
/// planner's own switching test (`funnel_rrt::switching::inclusion_ratio`, what `check-plan`
/// applies at a joint), at the ends and the middle of each clock window, the reference at the
/// centre of the region there: `ℓ·ρ²` is the level of `g`'s funnel the contained shell reaches.
fn containment_lines(g: &FunnelGenerator, spec: &SynthesisSpec, base: Option<&Path>) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for c in &spec.contains {
        let other = FunnelGenerator::load(&c.path(base))?;
        let (ea, eb) = (g.evaluator()?, other.evaluator()?);
        let (t0, t1) = c.clock.unwrap_or((0.0, g.horizon.unwrap_or(0.0)));
        let mut worst: f64 = 0.0;
        for t in [t0, 0.5 * (t0 + t1), t1] {
            let at = g.region.at(t);
            let xr: Vec<f64> =
                g.ref_state_vars.iter().map(|x| at.get(x).map_or(0.0, |iv| 0.5 * (iv.lo + iv.hi))).collect();
            let rho = funnel_rrt::switching::inclusion_ratio(&eb, 0.0, &ea, t, &xr)?;
            worst = worst.max(c.level * rho * rho);
        }
        let clocks =
            if g.horizon.is_some() { format!(" at clocks {t0}, {}, {t1}", 0.5 * (t0 + t1)) } else { String::new() };
        out.push(format!(
            "  contains            `{}` at level {}: it reaches level {worst:.4} of this funnel (the planner's switching test{clocks})",
            c.generator, c.level
        ));
    }
    Ok(out)
}

/// Runs `funnel synth`.
pub(crate) fn run(a: &SynthArgs) -> Result<ExitCode> {
    let system = System::load(&a.spec).with_context(|| format!("loading `{}`", a.spec))?;
    let spec = SynthesisSpec::from_system(&system).with_context(|| format!("reading `[synthesis]` of `{}`", a.spec))?;
    // A built-in name is no file; a spec file must not be overwritten by its own generator.
    let spec_path = Path::new(&a.spec);
    let inputs: Vec<&Path> = if spec_path.is_file() { vec![spec_path] } else { vec![] };
    crate::args::check_output(&a.output, &inputs)?;
    if !a.json {
        outln!("system `{}` (error map {})", system.name, system.error_map.as_str());
        outln!("  frame               {}", super::frame_text(&system));
    }
    // `[synthesis].contains` paths are read from the spec's folder.
    let base = a
        .generators
        .clone()
        .or_else(|| spec_path.is_file().then(|| spec_path.parent().unwrap_or(Path::new("")).to_path_buf()));
    let r = synthesize_with_progress(&system, &spec, a.verbose, a.threads.map(usize::from), base.as_deref())?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&summary_json(&r, &spec, &system))?);
    } else {
        print_summary(&r, &spec);
    }
    if let (Some(g), false) = (&r.generator, a.json) {
        for line in containment_lines(g, &spec, base.as_deref())? {
            outln!("{line}");
        }
    }
    match &r.generator {
        Some(g) => {
            crate::args::save_generator(g, &a.output)?;
            if !a.json {
                outln!("wrote {}", a.output.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        None => {
            eprintln!(
                "no certificate: no funnel generator was certified at any region scale p (best bracket [{}, {}]); nothing written",
                r.p_certified.map_or_else(|| "none".to_string(), |p| format!("{p:.4}")),
                r.p_failed.map_or_else(|| "none".to_string(), |p| format!("{p:.4}"))
            );
            if let Some(why) = r.why_uncertified() {
                eprintln!("  at the smallest p tried: {why}");
            }
            Ok(ExitCode::from(NO_CERTIFICATE))
        }
    }
}
