//! `funnel show`: a look at a generator file — its system, region, bounds, `V̂`, `β`, `K̂`, the
//! certificate and the funnel's extent — and, with `--svg`, a picture of its cross-sections
//! over the region (`crate::funnel_picture`). Given a scene file, its dimension, obstacles,
//! start and goal; a 3D scene's picture with `--svg` (a top and a side view) and `--mcap`
//! (Foxglove's `SceneUpdate` primitives, `funnel_rrt::export::spatial`). Given a plan file of
//! either dimension, its system, segments and duration, and its pictures: a plan in the plane
//! through the planar exporters (`funnel_rrt::export::PlanView`, as `funnel plan` draws it, without
//! the planner's tree), a plan in space through `funnel_rrt::export::SpatialView::of_plan`.

use crate::funnel_picture::{cross_sections, write_funnel_svg};
use anyhow::{Context, Result};
use clap::Args;
use funnel_core::FunnelGenerator;
use std::path::PathBuf;

/// Arguments of `funnel show`.
#[derive(Args)]
pub(crate) struct ShowArgs {
    /// The generator file (funnelgen.generator/1), a scene file (a JSON object with a
    /// `workspace`) or a plan file (funnelgen.plan/1, 2D or 3D).
    pub generator: PathBuf,
    /// Draw the funnel's cross-sections over the region (a generator), a 3D scene's top and
    /// side views, or a plan's picture, into this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// A 3D scene or a plan: write it as an MCAP file with Foxglove's SceneUpdate (open it in
    /// Foxglove's 3D panel).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Print the whole of V̂ and K̂ however many terms they have (else the first 12 of each).
    #[arg(long)]
    pub full: bool,
}

/// Terms of a polynomial printed without `--full`.
const SHOWN_TERMS: usize = 12;

/// A polynomial's text, cut after [`SHOWN_TERMS`] terms unless `full`.
fn poly_text(p: &funnel_core::Polynomial, full: bool) -> String {
    let n = p.num_terms();
    if full || n <= SHOWN_TERMS {
        return format!("{p:.6}");
    }
    // The display runs from the highest term down: keep the last SHOWN_TERMS of the stored order.
    let mut k = 0;
    let head = p.filter_terms(|_, _| {
        k += 1;
        k > n - SHOWN_TERMS
    });
    format!("{head:.6} + … ({} more terms; --full prints them)", n - SHOWN_TERMS)
}

fn interval_text(lo: f64, hi: f64) -> String {
    format!("[{lo:.6}, {hi:.6}]")
}

/// Runs `funnel show`.
pub(crate) fn run(a: &ShowArgs) -> Result<()> {
    let outputs: Vec<&std::path::Path> = a.svg.iter().chain(&a.mcap).map(PathBuf::as_path).collect();
    crate::args::check_outputs(&outputs, &[a.generator.as_path()])?;
    match file_kind(&a.generator) {
        Some(Kind::Scene(text)) => return show_scene(a, &text),
        Some(Kind::Plan) => return show_plan(a),
        None => {}
    }
    if a.mcap.is_some() {
        anyhow::bail!("--mcap draws a 3D scene or a plan; `{}` is a generator file", a.generator.display());
    }
    let g = FunnelGenerator::load(&a.generator)?;
    let system = g.system().context("the generator's system")?;
    outln!("generator `{}` ({})", g.name, a.generator.display());
    outln!("  system            {} (error map {})", g.system.name, g.error.as_str());
    outln!("  states            {}", g.state_vars.join(", "));
    outln!("  frame             {}", super::frame_text(&system));
    outln!("  errors            {}", g.error_vars.join(", "));
    match g.horizon {
        Some(h) => outln!("  horizon           T = {h} s (V̂ and K̂ depend on t ∈ [0, T])"),
        None => outln!("  horizon           none (time-invariant)"),
    }

    outln!("\nadmissible region R^s (reference states not listed are unrestricted)");
    for b in g.region.bounds() {
        if b.lower.is_constant() && b.upper.is_constant() {
            outln!("  {:<16}  {}", b.name, interval_text(b.lower.eval(0.0), b.upper.eval(0.0)));
        } else {
            let t = g.horizon.unwrap_or(1.0);
            outln!(
                "  {:<16}  {} at t = 0 … {} at t = {t} (polynomials in t: {:?} … {:?})",
                b.name,
                interval_text(b.lower.eval(0.0), b.upper.eval(0.0)),
                interval_text(b.lower.eval(t), b.upper.eval(t)),
                b.lower.0,
                b.upper.0
            );
        }
    }
    outln!("\nbounds");
    for (n, b) in g.input_vars.iter().zip(&g.input_bounds) {
        outln!("  input {:<10}  {}", n, interval_text(b.lo, b.hi));
    }
    for (n, b) in g.disturbance_vars.iter().zip(&g.disturbance_bounds) {
        outln!("  disturbance {:<4}  {}", n, interval_text(b.lo, b.hi));
    }
    for (n, b) in g.error_vars.iter().zip(&g.tracking_bounds) {
        match b {
            Some(b) => outln!("  tracking {:<7}  {}", n, interval_text(b.lo, b.hi)),
            None => outln!("  tracking {n:<7}  none"),
        }
    }

    outln!("\nfunnel  V̂ ≤ β,  β = {}", g.beta);
    outln!("  V̂ ({} terms, degree {}) = {}", g.v.num_terms(), g.v.degree(), poly_text(&g.v, a.full));
    for (n, k) in g.input_vars.iter().zip(&g.k) {
        outln!("  K̂_{n} ({} terms, degree {}) = {}", k.num_terms(), k.degree(), poly_text(k, a.full));
    }
    let sections = cross_sections(&g, &system)?;
    outln!("\nextent of the funnel in each error at the region's centre (half-widths of V̂ ≤ β)");
    for (n, w) in g.error_vars.iter().zip(&sections.half_widths) {
        outln!("  {n:<16}  ±{w:.6}");
    }

    let c = &g.certificate;
    outln!("\ncertificate");
    outln!("  solver            {}", if c.solver.is_empty() { "—" } else { &c.solver });
    match c.gamma {
        Some(gm) => outln!("  γ                 {gm:+.6e} (dV̂/dt ≤ γ on the funnel's boundary; negative certifies)"),
        None => outln!("  γ                 none"),
    }
    let min_margin = c.sos_margins.iter().copied().fold(f64::INFINITY, f64::min);
    outln!(
        "  SOS check         {} ({} constraints, smallest margin {})",
        if c.sos_check_passed { "passed" } else { "NOT passed" },
        c.sos_margins.len(),
        if c.sos_margins.is_empty() { "—".to_string() } else { format!("{min_margin:.3e}") }
    );
    outln!("  check level       {}", super::synth::check_level_text(c.sos_check_level()));
    match &c.monte_carlo {
        Some(mc) => outln!(
            "  Monte Carlo       {} runs (seed {}): {} funnel escapes, {} tracking escapes, max V̂/β {:.4}",
            mc.trials,
            mc.seed,
            mc.funnel_escapes,
            mc.tracking_escapes,
            mc.max_level
        ),
        None => outln!("  Monte Carlo       not run (funnel verify runs it)"),
    }
    match &c.proof {
        Some(p) => outln!(
            "  proof             attached: {} decision values of the decrease program{}{} (`funnel check` re-verifies it without a solver)",
            p.decrease.values.len(),
            if p.containment.is_some() { ", the containment program's" } else { "" },
            if c.shells.iter().any(|s| s.proof.is_some()) { ", every shell's" } else { "" }
        ),
        None => outln!("  proof             none (written before proofs were recorded; `funnel prove` attaches one)"),
    }
    outln!(
        "  seal              {}",
        if g.is_sealed() {
            "every certified field matches its digest"
        } else {
            "none (the fields are bound to nothing)"
        }
    );
    outln!("  certified         {}", if c.is_certified() { "yes" } else { "NO" });
    if c.shells.is_empty() {
        outln!("  shells            none (funnel dwell adds them: the dwell times of switching back)");
    }
    for sh in &c.shells {
        let bx: Vec<String> = sh
            .region
            .bounds()
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let (lo, hi) = sh.region.bounds_at(i, 0.0);
                format!("{} ∈ {}", b.name, interval_text(lo, hi))
            })
            .collect();
        outln!(
            "  shell             {} on {} ≤ V̂/β ≤ 1 for {} ({} check, {}); {}",
            super::dwell::shell_rate_text(sh),
            sh.level,
            if bx.is_empty() { "the whole region".to_string() } else { bx.join(", ") },
            match sh.check {
                funnel_core::generator::SosCheckLevel::Rigorous => "rigorous",
                funnel_core::generator::SosCheckLevel::FloatingPoint => "floating-point",
            },
            if sh.is_certified() { "certified" } else { "NOT certified" },
            super::dwell::shell_dwell_text(sh)
        );
    }
    let unknown: Vec<&String> = g.extra.keys().chain(c.extra.keys()).collect();
    if !unknown.is_empty() {
        outln!("  fields this version does not read (kept on save): {unknown:?}");
    }

    if let Some(svg) = &a.svg {
        write_funnel_svg(&g, &sections, svg).with_context(|| format!("writing {}", svg.display()))?;
        outln!("\nwrote {} ({})", svg.display(), sections.caption);
    }
    Ok(())
}

/// What a file that is not a generator holds.
enum Kind {
    /// A scene (a JSON object with a `workspace`), with its text.
    Scene(String),
    /// A plan (a `format` that names a plan format, of this version or another: the plan
    /// reader then says which it reads).
    Plan,
}

/// What the file holds if it is a scene or a plan, else `None` (the generator reader then says
/// what is wrong with it).
fn file_kind(path: &std::path::Path) -> Option<Kind> {
    let text = std::fs::read_to_string(path).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    if value.get("workspace").is_some() {
        return Some(Kind::Scene(text));
    }
    let format = value.get("format").and_then(|f| f.as_str())?;
    format.starts_with("funnelgen.plan").then_some(Kind::Plan)
}

/// `funnel show PLAN`: what the plan holds, and its pictures (see the module doc).
fn show_plan(a: &ShowArgs) -> Result<()> {
    use funnel_rrt::export::{mcap::write_mcap, svg::write_svg, write_spatial_mcap, write_spatial_svg};
    use funnel_rrt::export::{PlanView, SpatialView};
    use funnel_rrt::plan::AnyPlan;
    let path = a.generator.display();
    let plan = AnyPlan::load(&a.generator)?;
    let (system, segments, duration, samples) = match &plan {
        AnyPlan::Planar(p) => (&p.system, p.segments.len(), p.duration, p.samples().count()),
        AnyPlan::Spatial(p) => (&p.system, p.segments.len(), p.duration, p.samples().count()),
    };
    outln!("plan {path}: {}D, system `{system}`", plan.dimension());
    outln!("  segments          {segments} ({samples} reference samples)");
    outln!("  duration          {duration} s");
    match &plan {
        AnyPlan::Planar(p) => {
            if a.svg.is_some() || a.mcap.is_some() {
                let view = PlanView::of(p)?;
                if let Some(svg) = &a.svg {
                    write_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
                    outln!("wrote {}", svg.display());
                }
                if let Some(m) = &a.mcap {
                    write_mcap(&view, m)?;
                    outln!("wrote {}", m.display());
                }
            }
        }
        AnyPlan::Spatial(p) => {
            if a.svg.is_some() || a.mcap.is_some() {
                let view = SpatialView::of_plan(p)?;
                if let Some(svg) = &a.svg {
                    write_spatial_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
                    outln!("wrote {} (top and side views)", svg.display());
                }
                if let Some(m) = &a.mcap {
                    write_spatial_mcap(&view, m)?;
                    outln!(
                        "wrote {} (foxglove.SceneUpdate; the vehicle on {})",
                        m.display(),
                        funnel_rrt::export::mcap::TOPIC_VEHICLE
                    );
                }
            }
        }
    }
    Ok(())
}

/// `funnel show SCENE`: what the scene holds, and a 3D scene's pictures.
fn show_scene(a: &ShowArgs, text: &str) -> Result<()> {
    use funnel_rrt::export::{write_spatial_mcap, write_spatial_svg, SpatialView};
    use funnel_rrt::scene::{AnyScene, Shape3};
    let path = a.generator.display();
    let scene = AnyScene::from_json(text).with_context(|| format!("{path}: invalid scene"))?;
    match &scene {
        AnyScene::Planar(s) => {
            outln!("scene {path}: planar, workspace {:?}", s.workspace);
            let windowed = s.obstacles.iter().filter(|o| o.time_window.is_some()).count();
            outln!("  obstacles         {} ({windowed} with a time window)", s.obstacles.len());
            outln!("  start             {:?}", s.start);
            outln!("  goal              {:?}", s.goal);
            if a.svg.is_some() || a.mcap.is_some() {
                anyhow::bail!(
                    "a planar scene is drawn with its plan: `funnel plan {path} -g GEN --svg FILE --mcap FILE`"
                );
            }
        }
        AnyScene::Spatial(s) => {
            outln!("scene {path}: 3D, workspace {:?}", s.workspace);
            let count = |f: &dyn Fn(&Shape3) -> bool| s.obstacles.iter().filter(|o| f(&o.shape)).count();
            let windowed = s.obstacles.iter().filter(|o| o.time_window.is_some()).count();
            outln!(
                "  obstacles         {}: {} boxes, {} spheres, {} cylinders, {} convex hulls ({windowed} with a time window)",
                s.obstacles.len(),
                count(&|o| matches!(o, Shape3::Box(_))),
                count(&|o| matches!(o, Shape3::Sphere { .. })),
                count(&|o| matches!(o, Shape3::Cylinder { .. })),
                count(&|o| matches!(o, Shape3::Convex(_)))
            );
            outln!("  start             {:?}", s.start);
            outln!("  goal              {:?}", s.goal);
            let view = SpatialView::of_scene(s);
            if let Some(svg) = &a.svg {
                write_spatial_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
                outln!("wrote {} (top and side views)", svg.display());
            }
            if let Some(m) = &a.mcap {
                write_spatial_mcap(&view, m)?;
                outln!("wrote {} (foxglove.SceneUpdate on {})", m.display(), funnel_rrt::export::mcap::TOPIC_OBSTACLES);
            }
        }
    }
    Ok(())
}
