//! Shortcutting: replace a stretch of the path between two of its nodes by the reference
//! model's exact connection between them ([`crate::model::ReferenceModel::connect`]: the
//! curvature-bounded path with a speed ramp for the car, least-energy inputs for a linear
//! model), when that is faster and every constraint still holds. A model without exact
//! steering keeps the path as the tree found it.
//!
//! A shortcut from node `i` to node `j` lands exactly on node `j`'s state, under the generator
//! the path already uses there, so the rest of the path is unchanged — except in time: it now starts earlier, so where obstacles
//! have time windows the rest is walked again at its new times before the shortcut is kept.
//! The path's edges are first split every [`SPLIT_STEPS`] steps, so that corners can be cut
//! anywhere, not only at tree nodes. Then one greedy pass from the start, trying the farthest
//! nodes first: deterministic, and bounded by `n²/2` walks for a path of `n` nodes.

use super::node::Node;
use super::{walk, SampleRule, WalkSpec};
use crate::geometry::Geometry;
use crate::model::Phase;
use crate::problem::Problem;

/// Steps between the join points an edge is split into (about a metre at the top speed).
pub const SPLIT_STEPS: usize = 20;

/// The path with every edge split into pieces of at most `every` steps.
fn split<G: Geometry>(problem: &Problem<G>, path: Vec<Node>, every: usize) -> Vec<Node> {
    let mut out: Vec<Node> = Vec::with_capacity(path.len());
    let mut it = path.into_iter();
    let Some(first) = it.next() else { return out };
    out.push(first);
    for node in it {
        let prev = out.last().expect("non-empty");
        let (mut x, mut t) = (prev.state.clone(), prev.time);
        let mut piece: Vec<Phase> = Vec::new();
        let mut count = 0;
        for p in &node.phases {
            for _ in 0..p.steps {
                problem.model.propagate(&mut x, &p.input, p.dt);
                t += p.dt;
                match piece.last_mut() {
                    Some(last) if last.input == p.input && last.dt == p.dt => last.steps += 1,
                    _ => piece.push(Phase { input: p.input.clone(), dt: p.dt, steps: 1 }),
                }
                count += 1;
                if count == every {
                    out.push(Node {
                        state: x.clone(),
                        time: t,
                        parent: None,
                        generator: node.generator,
                        phases: std::mem::take(&mut piece),
                    });
                    count = 0;
                }
            }
        }
        if !piece.is_empty() {
            out.push(Node { state: x, time: t, parent: None, generator: node.generator, phases: piece });
        }
        // The split end is the node itself up to rounding; keep the node's own state.
        if let Some(last) = out.last_mut() {
            last.state = node.state.clone();
            last.time = node.time;
        }
    }
    out
}

/// The path straightened by one greedy pass.
pub(crate) fn shortcut<G: Geometry>(
    problem: &Problem<G>,
    path: Vec<Node>,
    rules: &[SampleRule<G>],
    checks: &mut u64,
) -> Vec<Node> {
    let mut path = split(problem, path, SPLIT_STEPS);
    let timed = G::timed(&problem.scene);
    let mut i = 0;
    while i + 2 < path.len() {
        for j in (i + 2..path.len()).rev() {
            if let Some(joined) = try_join(problem, &path, i, j, rules, timed, checks) {
                // Nodes i + 1 ..= j become the one joined edge; the rest starts earlier.
                let shift = joined.time - path[j].time;
                path.splice(i + 1..=j, [joined]);
                for n in &mut path[i + 2..] {
                    n.time += shift;
                }
                break;
            }
        }
        i += 1;
    }
    path
}

/// The direct edge from node `i` to node `j` that replaces nodes `i + 1 ..= j`, if it is valid,
/// faster, and leaves every later edge valid (walked again at its earlier times where
/// obstacles have time windows).
fn try_join<G: Geometry>(
    problem: &Problem<G>,
    path: &[Node],
    i: usize,
    j: usize,
    rules: &[SampleRule<G>],
    timed: bool,
    checks: &mut u64,
) -> Option<Node> {
    let (a, b) = (&path[i], &path[j]);
    // One generator over the stretch, the one already in force after node i: then no
    // switching condition changes.
    let g = path[i + 1].generator;
    if path[i + 1..=j].iter().any(|n| n.generator != g) {
        return None;
    }
    let phases = problem.model.connect(g, &a.state, &b.state, rules[g].max_dt, b.time - a.time - 1e-9)?;
    let check_start = a.generator != g;
    let last = j + 1 == path.len();
    let spec = WalkSpec {
        generator: g,
        rule: &rules[g],
        start: (&a.state, a.time),
        phases: &phases,
        check_start,
        stop_at_goal: last,
    };
    let w = walk(problem, &spec, checks);
    let steps: usize = phases.iter().map(|p| p.steps).sum();
    if w.blocked.is_some() || (w.valid_steps < steps && !w.reached_goal) {
        return None;
    }
    if last {
        if !w.reached_goal {
            return None;
        }
    } else {
        // The join must land on node j exactly for the rest to stay as it is; headings are
        // equal modulo a full turn (a loop removed is a turn of 2π less).
        if problem.model.state_distance(&w.end, &b.state) > 1e-6 {
            return None;
        }
    }
    let kept = super::truncate(&phases, w.valid_steps);
    let joined = Node { state: w.end, time: w.end_time, parent: None, generator: g, phases: kept };
    if !last && timed {
        let shift = joined.time - b.time;
        let mut prev = (&joined.state, joined.time, joined.generator);
        for n in &path[j + 1..] {
            let spec = WalkSpec {
                generator: n.generator,
                rule: &rules[n.generator],
                start: (prev.0, prev.1),
                phases: &n.phases,
                check_start: prev.2 != n.generator,
                stop_at_goal: false,
            };
            if walk(problem, &spec, checks).blocked.is_some() {
                return None;
            }
            prev = (&n.state, n.time + shift, n.generator);
        }
    }
    Some(joined)
}
