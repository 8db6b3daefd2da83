//! A path of tree nodes as a plan file: every phase of every edge becomes a segment (its
//! inputs are held over equal steps), with the states propagated exactly from the start.

use super::rrt::Node;
use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
use crate::problem::Problem;

/// The plan of `path` (its first node is the start reference).
pub(crate) fn assemble(problem: &Problem, path: &[Node], mut stats: PlanStats) -> Plan {
    let mut segments = Vec::new();
    let mut x = path[0].state;
    let mut t = 0.0;
    for n in &path[1..] {
        for p in &n.phases {
            let mut states = Vec::with_capacity(p.steps + 1);
            states.push(x.to_vec());
            for _ in 0..p.steps {
                problem.car.step(&mut x, &p.input, p.dt);
                states.push(x.to_vec());
            }
            segments.push(Segment {
                generator: n.generator,
                t0: t,
                clock0: 0.0,
                dt: p.dt,
                states,
                inputs: vec![p.input.to_vec(); p.steps],
            });
            t += p.duration();
        }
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
