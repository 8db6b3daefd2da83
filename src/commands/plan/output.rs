//! What every planner behind `funnel plan` writes and reports the same way: the plan file, its
//! pictures, the exit codes.

use super::args::PlanArgs;
use anyhow::{Context, Result};
use funnel_rrt::export::{
    mcap::write_mcap, svg::write_svg, write_spatial_mcap, write_spatial_svg, PlanView, SpatialView,
};
use std::path::{Path, PathBuf};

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
    let files = PlanFiles { plan: a.output.as_deref(), svg: a.svg.as_deref(), mcap: a.mcap.as_deref() };
    for written in files.write(p, tree, runs)? {
        if !a.json {
            outln!("wrote {}", written.display());
        }
    }
    Ok(())
}

/// Writes what `a` asks for of a plan in space — the plan file, the SVG (a top and a side
/// view) and the MCAP (Foxglove `SceneUpdate`s: the scene, the reference, the funnel, the
/// vehicle) — and says so unless `--json`.
pub(crate) fn write_spatial_outputs(a: &PlanArgs, p: &funnel_rrt::SpatialPlan) -> Result<()> {
    let mut written = Vec::new();
    if let Some(out) = &a.output {
        p.save(out)?;
        written.push(out.clone());
    }
    if a.svg.is_some() || a.mcap.is_some() {
        let view = SpatialView::of_plan(p)?;
        if let Some(svg) = &a.svg {
            write_spatial_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
            written.push(svg.clone());
        }
        if let Some(m) = &a.mcap {
            write_spatial_mcap(&view, m)?;
            written.push(m.clone());
        }
    }
    if !a.json {
        for w in written {
            outln!("wrote {}", w.display());
        }
    }
    Ok(())
}

/// Where a plan and its pictures go (each optional).
pub(crate) struct PlanFiles<'a> {
    /// The plan file (`funnelgen.plan/1`).
    pub plan: Option<&'a Path>,
    /// The SVG picture.
    pub svg: Option<&'a Path>,
    /// The MCAP log (Foxglove schemas).
    pub mcap: Option<&'a Path>,
}

impl PlanFiles<'_> {
    /// Writes plan `p` (atomically) and its pictures, with the planner's `tree` and closed-loop
    /// `runs` drawn; returns the paths written, in that order.
    pub(crate) fn write(
        &self,
        p: &funnel_rrt::Plan,
        tree: Vec<Vec<[f64; 2]>>,
        runs: Vec<Vec<(f64, [f64; 2])>>,
    ) -> Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        if let Some(out) = self.plan {
            p.save(out)?;
            written.push(out.to_path_buf());
        }
        if self.svg.is_some() || self.mcap.is_some() {
            let mut view = PlanView::of(p)?;
            view.tree = tree;
            view.runs = runs;
            if let Some(svg) = self.svg {
                write_svg(&view, svg).with_context(|| format!("writing {}", svg.display()))?;
                written.push(svg.to_path_buf());
            }
            if let Some(m) = self.mcap {
                write_mcap(&view, m)?;
                written.push(m.to_path_buf());
            }
        }
        Ok(written)
    }
}

/// The `q`-quantile of sorted values (nearest rank).
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}
