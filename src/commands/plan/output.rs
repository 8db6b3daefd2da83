//! What every planner behind `funnel plan` writes and reports the same way: the plan file, its
//! pictures, the exit codes.

use super::args::PlanArgs;
use anyhow::{Context, Result};
use funnel_rrt::export::{mcap::write_mcap, svg::write_svg, PlanView};

/// Exit code when no plan was found within the limits.
pub(super) const EXIT_NO_PLAN: u8 = 5;

/// Exit code when a plan was found but is not certified (a joint fails the switching rule, a
/// generator is not certified) or `--check-trials` found a failing plan.
pub(super) const EXIT_NOT_CERTIFIED: u8 = 4;

/// Writes what `a` asks for of plan `p` — the plan file (`-o`), the SVG and the MCAP, with the
/// planner's `tree` and closed-loop `runs` drawn — and says so unless `--json`. Every planner
/// behind `funnel plan` ends here.
pub(crate) fn write_outputs(
    a: &PlanArgs,
    p: &funnel_rrt::Plan,
    tree: Vec<Vec<[f64; 2]>>,
    runs: Vec<Vec<(f64, [f64; 2])>>,
) -> Result<()> {
    if let Some(out) = &a.output {
        p.save(out)?;
        if !a.json {
            outln!("wrote {}", out.display());
        }
    }
    if a.svg.is_some() || a.mcap.is_some() {
        let mut view = PlanView::of(p)?;
        view.tree = tree;
        view.runs = runs;
        if let Some(svg) = &a.svg {
            write_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
            if !a.json {
                outln!("wrote {}", svg.display());
            }
        }
        if let Some(m) = &a.mcap {
            write_mcap(&view, m)?;
            if !a.json {
                outln!("wrote {}", m.display());
            }
        }
    }
    Ok(())
}

/// The `q`-quantile of sorted values (nearest rank).
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}
