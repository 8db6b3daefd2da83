//! A path of tree nodes as a plan file: every phase of every edge becomes a segment (its
//! inputs are held over equal steps), with the states propagated exactly from the start
//! ([`push_phases`], which the waypoint planner's legs go through too).

use super::rrt::Node;
use crate::model::{CarModel, Phase};
use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
use crate::problem::Problem;

/// The plan of `path` (its first node is the start reference).
pub(crate) fn assemble(problem: &Problem, path: &[Node], mut stats: PlanStats) -> Plan {
    let mut segments = Vec::new();
    let mut x = path[0].state;
    let mut t = 0.0;
    for n in &path[1..] {
        push_phases(&problem.car, n.generator, None, &n.phases, &mut x, &mut t, &mut segments);
    }
    stats.nodes = stats.nodes.max(path.len());
    Plan {
        format: PLAN_FORMAT.into(),
        system: problem.system.name.clone(),
        scene: problem.scene.clone(),
        generators: problem.generators.clone(),
        start: problem.scene.start.clone(),
        segments,
        duration: t,
        stats,
    }
}

/// Appends one segment per phase under `generator`, propagating the car exactly from `x` at plan
/// time `t` (both advanced); `clock0` is a time-varying generator's clock at the first phase
/// (it advances with plan time), `None` for a time-invariant one (every `clock0` is 0).
pub(crate) fn push_phases(
    car: &CarModel,
    generator: usize,
    clock0: Option<f64>,
    phases: &[Phase],
    x: &mut [f64; 4],
    t: &mut f64,
    segments: &mut Vec<Segment>,
) {
    let mut clock = clock0;
    for p in phases {
        let mut states = Vec::with_capacity(p.steps + 1);
        states.push(x.to_vec());
        for _ in 0..p.steps {
            car.step(x, &p.input, p.dt);
            states.push(x.to_vec());
        }
        segments.push(Segment {
            generator,
            t0: *t,
            clock0: clock.unwrap_or(0.0),
            dt: p.dt,
            states,
            inputs: vec![p.input.to_vec(); p.steps],
        });
        *t += p.duration();
        clock = clock.map(|c| c + p.duration());
    }
}
