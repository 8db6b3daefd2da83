//! A path of tree nodes as a plan file: every phase of every edge becomes a segment (its
//! inputs are held over equal steps), with the states propagated exactly from the start
//! (`push_phases`, which the waypoint planner's legs go through too).

use super::node::Node;
use crate::geometry::Geometry;
use crate::model::{Phase, ReferenceModel};
use crate::plan::{Plan, PlanScene, PlanStats, Segment, PLAN_FORMAT};
use crate::problem::Problem;

/// The plan of `path` (its first node is the start reference).
pub(crate) fn assemble<G: Geometry>(problem: &Problem<G>, path: &[Node], mut stats: PlanStats) -> Plan<G::Scene> {
    let mut segments = Vec::new();
    let mut x = path[0].state.clone();
    let mut t = 0.0;
    for n in &path[1..] {
        push_phases(problem.model.as_ref(), n.generator, None, &n.phases, &mut x, &mut t, &mut segments);
    }
    stats.nodes = stats.nodes.max(path.len());
    Plan {
        format: PLAN_FORMAT.into(),
        system: problem.system.name.clone(),
        scene: problem.scene.clone(),
        generators: problem.generators.clone(),
        start: problem.scene.start().to_vec(),
        segments,
        duration: t,
        stats,
    }
}

/// Appends the phases under `generator` as segments, propagating the reference model from `x` at
/// plan time `t` (both advanced): consecutive phases of the same step join one segment (each
/// step keeps its own input), so a linear model's least-energy inputs, which change every
/// step, make one segment, not one per step. `clock0` is a time-varying generator's clock at
/// the first phase (it advances with plan time), `None` for a time-invariant one (every
/// `clock0` is 0).
pub(crate) fn push_phases(
    model: &dyn ReferenceModel,
    generator: usize,
    clock0: Option<f64>,
    phases: &[Phase],
    x: &mut [f64],
    t: &mut f64,
    segments: &mut Vec<Segment>,
) {
    let mut clock = clock0;
    let mut i = 0;
    while i < phases.len() {
        let dt = phases[i].dt;
        let mut states = vec![x.to_vec()];
        let mut inputs = Vec::new();
        let start = *t;
        let clock_start = clock.unwrap_or(0.0);
        while i < phases.len() && phases[i].dt == dt {
            let p = &phases[i];
            for _ in 0..p.steps {
                model.propagate(x, &p.input, p.dt);
                states.push(x.to_vec());
                inputs.push(p.input.clone());
            }
            *t += p.duration();
            clock = clock.map(|c| c + p.duration());
            i += 1;
        }
        segments.push(Segment { generator, t0: start, clock0: clock_start, dt, states, inputs });
    }
}
