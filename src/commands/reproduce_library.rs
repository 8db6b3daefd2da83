//! The funnel-library comparison of the paper (its Fig. 5), a row of `funnel reproduce
//! --planning`: from `(0, 0)` heading up with a speed `v₀ ∈ [0.5, 2.5]` known only at run time,
//! reach a 1 × 2 target `G` — a pocket between two walls under a cap, so it is entered from
//! below — at `v* = 1.5`, with the centre of `G` anywhere in `[−5, 5] × [1, 6]`.
//!
//! * **One generator with a planner**: the vehicle manoeuvring generator and the funnel-tree
//!   RRT with cruise speed 1.5, one plan per case on a grid of target centres × initial speeds
//!   (seed 1 within 1 s; seeds 2–4 within 0.5 s each where it fails); a case is solved when a
//!   plan is found whose reference ends at 1.5 m/s.
//! * **A library of fixed references**, each with a funnel computed for that reference alone:
//!   the candidates are the references the planner found (one per solved case, each starting
//!   at its case's `v₀`). A fixed reference only ever takes the values of its own speed ramp
//!   and its curves, so its funnel only needs to hold for references in the box
//!   `v_r ∈ [min(v₀, 1.5), max(v₀, 1.5)]`, `|u_r1| ≤ 1`, `|u_r2| ≤ p`; the smallest level `c`
//!   with a certified shell decrease there (`funnel_synth::shell`, bisection) makes
//!   `{V̂ ≤ cβ}` an invariant funnel for it — smaller than the generator's `{V̂ ≤ β}`, certified
//!   by the same SOS machinery. A candidate solves a case when the true start (`v₀` of the case)
//!   is in its funnel at `t = 0` and its funnel, checked as `check-plan` checks a plan, clears
//!   that case's walls and ends inside its `G`. The library is the greedy set cover of every
//!   case the candidates can solve.
//!
//! Cases whose start funnel already meets a wall (a target right at the start) are impossible
//! for both and are counted apart.

use anyhow::Result;
use funnel_core::{FunnelGenerator, NamedBox};
use funnel_rrt::{check_plan, CheckOptions, Plan, PlannerOptions, Problem, ProblemOptions, Scene};
use funnel_sos::SosSettings;
use funnel_synth::shell::lowest_level;
use funnel_synth::SynthesisSpec;
use std::time::Instant;

/// The target speed.
const V_STAR: f64 = 1.5;

/// One case: target centre and initial speed.
#[derive(Clone, Copy, Debug)]
struct Case {
    cx: f64,
    cy: f64,
    v0: f64,
}

/// The grid of cases: target centres × initial speeds.
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    /// Centres' x.
    pub xs: Vec<f64>,
    /// Centres' y.
    pub ys: Vec<f64>,
    /// Initial speeds.
    pub speeds: Vec<f64>,
}

impl Grid {
    /// The comparison's grid: centres every 0.5 m over `[−5, 5] × [1, 6]`, speeds every
    /// 0.25 m/s over `[0.5, 2.5]`: 21 · 11 · 9 = 2079 cases.
    pub(crate) fn paper() -> Self {
        Grid {
            xs: (0..=20).map(|i| -5.0 + 0.5 * i as f64).collect(),
            ys: (0..=10).map(|j| 1.0 + 0.5 * j as f64).collect(),
            speeds: (0..=8).map(|k| 0.5 + 0.25 * k as f64).collect(),
        }
    }

    /// A coarse grid for a quick look (and the test suite): 3 · 2 centres, 2 speeds.
    pub(crate) fn coarse() -> Self {
        Grid { xs: vec![-2.0, 0.0, 2.0], ys: vec![3.0, 5.0], speeds: vec![1.0, 1.5] }
    }

    fn cases(&self) -> Vec<Case> {
        let mut out = Vec::new();
        for &cx in &self.xs {
            for &cy in &self.ys {
                for &v0 in &self.speeds {
                    out.push(Case { cx, cy, v0 });
                }
            }
        }
        out
    }
}

/// The scene of a case: the pocket `G` between two 0.6 m walls under a 0.6 m cap; `None` when
/// the start lies in a wall (an impossible case).
fn scene(c: Case) -> Option<Scene> {
    let (x0, x1, y0, y1) = (c.cx - 0.5, c.cx + 0.5, c.cy - 1.0, c.cy + 1.0);
    let text = serde_json::json!({
        "workspace": [-8.0, -3.0, 8.0, 10.0],
        "obstacles": [
            {"box": [x0 - 0.6, y0, x0, y1]},
            {"box": [x1, y0, x1 + 0.6, y1]},
            {"box": [x0 - 0.6, y1, x1 + 0.6, y1 + 0.6]},
        ],
        "start": [0.0, 0.0, 0.0, c.v0],
        "goal": {"box": [x0, y0, x1, y1]},
    });
    Scene::from_json(&text.to_string()).ok()
}

/// What the comparison found.
pub(crate) struct LibraryReport {
    /// Cases on the grid.
    pub cases: usize,
    /// Cases impossible for both (the start's funnel meets a wall).
    pub impossible: usize,
    /// Cases the one generator and the planner solved.
    pub generator_solved: usize,
    /// Median planning time per case, ms.
    pub generator_median_ms: f64,
    /// Funnel level per initial speed of the library's references, `(v₀, c)`.
    pub levels: Vec<(f64, f64)>,
    /// Cases some library candidate solves.
    pub library_coverable: usize,
    /// The greedy set cover's size.
    pub library_size: usize,
    /// The continuous-speed lower bound on the library's size: speed bins a reference covers.
    pub speed_half_width: f64,
    /// Wall-clock time of the whole comparison, seconds.
    pub seconds: f64,
}

/// The lowest certified shell level for the box (bisection, 6 steps), 1 (the whole funnel)
/// when none certifies.
fn smallest_level(g: &FunnelGenerator, bx: &NamedBox) -> Result<f64> {
    let system = g.system()?;
    let spec = SynthesisSpec::from_system(&system)?;
    Ok(lowest_level(&system, &spec, g, bx, 6, &SosSettings::default())?.and_then(|r| r.shell).map_or(1.0, |s| s.level))
}

/// Runs the comparison with the vehicle manoeuvring generator on `grid`.
pub(crate) fn run(bicycle: &FunnelGenerator, grid: &Grid) -> Result<LibraryReport> {
    let started = Instant::now();
    let all = grid.cases();
    // (a) One generator with the planner, on both cores.
    let opts = PlannerOptions { cruise_speed: Some(V_STAR), ..PlannerOptions::default() };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).max(1);
    let solve = |c: &Case| -> (bool, Option<Plan>, f64) {
        let Some(Ok(problem)) = scene(*c).map(|s| Problem::new(s, vec![bicycle.clone()], ProblemOptions::default()))
        else {
            return (true, None, 0.0); // impossible: the start's funnel meets a wall
        };
        // Seed 1 with a 1 s limit; a case it misses gets seeds 2–4 at 0.5 s each. The time per
        // case is the first attempt's.
        let mut first_ms = None;
        for seed in 1..=4u64 {
            let o = PlannerOptions { seed, time_limit: if seed == 1 { 1.0 } else { 0.5 }, ..opts.clone() };
            let Ok(o) = funnel_rrt::plan(&problem, &o) else { break };
            first_ms.get_or_insert(o.stats.planning_ms);
            let plan = o.plan.filter(|p| {
                let last = p.segments.last().and_then(|s| s.states.last());
                last.is_some_and(|x| (x[3] - V_STAR).abs() <= 1e-6)
            });
            if plan.is_some() {
                return (false, plan, first_ms.unwrap_or(0.0));
            }
        }
        (false, None, first_ms.unwrap_or(0.0))
    };
    let chunk = all.len().div_ceil(threads);
    let results: Vec<(bool, Option<Plan>, f64)> = std::thread::scope(|s| {
        let hs: Vec<_> =
            all.chunks(chunk).map(|part| s.spawn(move || part.iter().map(solve).collect::<Vec<_>>())).collect();
        hs.into_iter().flat_map(|h| h.join().expect("a planning worker panicked")).collect()
    });
    let impossible = results.iter().filter(|r| r.0).count();
    let generator_solved = results.iter().filter(|r| r.1.is_some()).count();
    let mut ms: Vec<f64> = results.iter().filter(|r| !r.0).map(|r| r.2).collect();
    ms.sort_by(f64::total_cmp);
    let generator_median_ms = super::plan::quantile(&ms, 0.5);
    eprintln!(
        "   one generator: {generator_solved}/{} solved, {impossible} impossible ({:.1} s)",
        all.len() - impossible,
        started.elapsed().as_secs_f64()
    );

    // (b) The library: a funnel level per initial speed (the box of a reference's own values).
    let p = bicycle
        .region
        .bounds()
        .iter()
        .enumerate()
        .find(|(_, b)| b.name == "u_r2")
        .map(|(i, _)| bicycle.region.bounds_at(i, 0.0).1)
        .unwrap_or(0.0);
    // One bisection per initial speed, the speeds split over the cores.
    let speeds = grid.speeds.clone();
    let level_for = |v0: f64| -> Result<(f64, f64)> {
        let bx = NamedBox::new()
            .with("v_r", v0.min(V_STAR), v0.max(V_STAR))?
            .with("u_r1", -1.0, 1.0)?
            .with("u_r2", -p, p)?;
        Ok((v0, smallest_level(bicycle, &bx)?))
    };
    let chunk = speeds.len().div_ceil(threads);
    let levels: Vec<(f64, f64)> = std::thread::scope(|s| {
        let hs: Vec<_> = speeds
            .chunks(chunk)
            .map(|part| s.spawn(move || part.iter().map(|&v| level_for(v)).collect::<Vec<_>>()))
            .collect();
        hs.into_iter().flat_map(|h| h.join().expect("a shell worker panicked")).collect::<Result<Vec<_>>>()
    })?;
    eprintln!("   library funnel levels certified ({:.1} s)", started.elapsed().as_secs_f64());
    let level_of = |v0: f64| levels.iter().find(|(v, _)| (v - v0).abs() < 1e-9).map_or(1.0, |(_, c)| *c);
    let ev = bicycle.evaluator()?;
    // How far v₀ may differ from a reference's start at level c: V̂(0, 0, 0, Δv) ≤ cβ.
    let reach = |c: f64| -> f64 {
        let one = ev.value(0.0, &[0.0, 0.0, 0.0, 1.0], &[0.0, 0.0, 0.0, 1.5]).unwrap_or(f64::INFINITY);
        (c * ev.beta() / one).sqrt()
    };
    let candidates: Vec<(usize, &Plan)> =
        results.iter().enumerate().filter_map(|(i, r)| r.1.as_ref().map(|p| (i, p))).collect();
    let check = CheckOptions { trials: 0, ..CheckOptions::default() };
    let cover_of = |&(i, plan): &(usize, &Plan)| -> Vec<usize> {
        let c0 = all[i];
        let c = level_of(c0.v0);
        let mut g = plan.generators[0].clone();
        g.beta *= c;
        // The library funnel {V̂ ≤ cβ} is certified by the parent's shell at level c, which a
        // plan file cannot say: unsealed, it is "not certified" to the checker, and every other
        // obligation must hold (`library_covers`).
        g.certificate.digests.clear();
        let end = plan.segments.last().and_then(|s| s.states.last()).cloned().unwrap_or_default();
        let dv = reach(c);
        let mut out = Vec::new();
        for (j, case) in all.iter().enumerate() {
            // Cheap necessary conditions first: the start in the funnel, the end inside G.
            if (case.v0 - c0.v0).abs() > dv
                || (case.cx - end[0]).abs() > 0.5
                || (case.cy - end[1]).abs() > 1.0
                || results[j].0
            {
                continue;
            }
            let mut p = plan.clone();
            p.generators = vec![g.clone(); p.generators.len()];
            let Some(sc) = scene(*case) else { continue };
            p.scene = sc;
            p.start = vec![0.0, 0.0, 0.0, case.v0];
            if check_plan(&p, &check).is_ok_and(|r| library_covers(&r)) {
                out.push(j);
            }
        }
        out
    };
    let chunk = candidates.len().div_ceil(threads).max(1);
    let covers: Vec<Vec<usize>> = std::thread::scope(|s| {
        let hs: Vec<_> = candidates
            .chunks(chunk)
            .map(|part| s.spawn(move || part.iter().map(cover_of).collect::<Vec<_>>()))
            .collect();
        hs.into_iter().flat_map(|h| h.join().expect("a coverage worker panicked")).collect()
    });
    eprintln!("   coverage of {} candidates ({:.1} s)", candidates.len(), started.elapsed().as_secs_f64());
    // Greedy set cover.
    let mut covered = vec![false; all.len()];
    let coverable: Vec<usize> = {
        let mut any = vec![false; all.len()];
        covers.iter().flatten().for_each(|&j| any[j] = true);
        (0..all.len()).filter(|&j| any[j]).collect()
    };
    let mut left = coverable.len();
    let mut size = 0;
    while left > 0 {
        let (best, gain) = covers
            .iter()
            .enumerate()
            .map(|(k, c)| (k, c.iter().filter(|&&j| !covered[j]).count()))
            .max_by_key(|&(k, g)| (g, std::cmp::Reverse(k)))
            .expect("candidates");
        if gain == 0 {
            break;
        }
        for &j in &covers[best] {
            if !covered[j] {
                covered[j] = true;
                left -= 1;
            }
        }
        size += 1;
    }
    let speed_half_width = levels.iter().map(|(_, c)| reach(*c)).fold(f64::INFINITY, f64::min);
    Ok(LibraryReport {
        cases: all.len(),
        impossible,
        generator_solved,
        generator_median_ms,
        levels,
        library_coverable: coverable.len(),
        library_size: size,
        speed_half_width,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Whether a library funnel's plan holds: every obligation of the check but the generator's
/// own certificate (the funnel `{V̂ ≤ cβ}` is certified by its parent's shell, see above), and
/// no failed run.
fn library_covers(r: &funnel_rrt::CheckReport) -> bool {
    r.problems.iter().all(|m| m.starts_with("generator ") && m.contains("is not certified"))
        && r.funnel_escapes == 0
        && r.collisions == 0
        && r.goal_misses == 0
}
