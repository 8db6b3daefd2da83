//! The funnel-tree RRT.
//!
//! Nodes are reference states with their plan time and generator; an edge is a reference
//! segment generated inside the generator's region by the reference model's steering towards a
//! sampled target ([`crate::model::ReferenceModel::steer`]: for the kinematic car the exact
//! curvature-bounded path towards a sampled pose with a speed ramp to the cruise speed, for a
//! linear model the least-energy inputs to a state at the target, for the general model the
//! best of several sampled held inputs), cut at a maximum length, and is kept (its valid
//! prefix) only when every sample is admissible and its funnel is free (`walk`). Under one
//! time-invariant generator, edges concatenate with no further check: the funnel is an
//! invariant tube while the reference stays in the region. A child edge may change generator
//! at its node only where the switching test holds ([`crate::switching::can_switch`]) and the
//! node's reference is admissible for the new generator.
//!
//! Targets are positions with a direction of travel drawn uniformly in the workspace or, with
//! probability `goal_bias`, a point of the goal region approached from the nearest node.
//! Nearest neighbours come from a k-d tree over `(x, y, w d_x, w d_y)` (in space
//! `(x, y, z, w d_x, w d_y)`), `d` the direction of travel the model gives a state (the
//! heading's, for a vehicle) — for the car a cheap proxy for the curvature-bounded path length
//! (`w` is `heading_weight` turning radii; 0 for a model that does not turn, which is nearest in
//! position alone). In space targets are drawn in the workspace's box and carry a height the
//! reference model steers to ([`crate::model::Target::height`]); the tree is the same. The search stops at the first node whose
//! funnel lies in the goal, then [`super::shortcut`] straightens the path. The same problem,
//! options and seed give the same plan.

use super::lead::Lead;
use super::node::Node;
use super::{positive, truncate, walk, SampleRule, WalkSpec};
use crate::geometry::{CrossSection, Geometry};
use crate::model::SteerOptions;
use crate::plan::{Plan, PlanStats};
use crate::problem::{PlanningError, Problem};
use crate::switching::can_switch;
use funnel_core::CancelFlag;
use kiddo::{MutableKdTree, SquaredEuclidean};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Options of the funnel-tree RRT.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerOptions {
    /// Seed of every random choice.
    pub seed: u64,
    /// Wall-clock limit, seconds.
    pub time_limit: f64,
    /// Largest number of samples.
    pub max_iterations: usize,
    /// Probability of sampling the goal.
    pub goal_bias: f64,
    /// Longest edge, metres of path.
    pub max_edge_length: f64,
    /// Distance between checked samples at the top speed, metres.
    pub sample_spacing: f64,
    /// Weight of the heading in the nearest-neighbour metric, in turning radii.
    pub heading_weight: f64,
    /// Cruise speed of the reference; `None`: the region's top speed.
    pub cruise_speed: Option<f64>,
    /// Probability of trying a change of generator at a node (when several are given).
    pub switch_bias: f64,
    /// Probability of a target near the geometric lead (`planner/lead.rs`: a free polyline
    /// from the start to the goal for a ball of the smallest funnel), when one is found;
    /// `None`: the dimension's default, [`DEFAULT_LEAD_BIAS`].
    pub lead_bias: Option<f64>,
    /// Straighten the found path.
    pub shortcut: bool,
    /// Keep the tree's edges as polylines for pictures.
    pub record_tree: bool,
    /// Stops the search at its next check (every 32 samples) when raised: a Ctrl-C from Python
    /// or a caller's deadline. The outcome then has no plan and says why.
    pub cancel: Option<CancelFlag>,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            time_limit: 10.0,
            max_iterations: 200_000,
            goal_bias: 0.1,
            max_edge_length: 2.5,
            sample_spacing: 0.05,
            heading_weight: 4.0,
            cruise_speed: None,
            switch_bias: 0.3,
            lead_bias: None,
            shortcut: true,
            record_tree: false,
            cancel: None,
        }
    }
}

impl PlannerOptions {
    fn validate(&self) -> Result<(), PlanningError> {
        positive("time_limit", self.time_limit)?;
        positive("max_edge_length", self.max_edge_length)?;
        positive("sample_spacing", self.sample_spacing)?;
        positive("heading_weight", self.heading_weight)?;
        if let Some(v) = self.cruise_speed {
            positive("cruise_speed", v)?;
        }
        for (name, p) in [
            ("goal_bias", self.goal_bias),
            ("switch_bias", self.switch_bias),
            ("lead_bias", self.lead_bias.unwrap_or(0.0)),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(PlanningError::Option { name, message: format!("is a probability, got {p}") });
            }
        }
        if self.max_iterations == 0 {
            return Err(PlanningError::Option { name: "max_iterations", message: "must be at least 1".into() });
        }
        Ok(())
    }
}

/// The lead bias when [`PlannerOptions::lead_bias`] is `None`, by dimension: none in the plane
/// (the paper's scenes have wide passages, and their plans and benchmarks are the RRT's own),
/// one target in two in space, where a window in a wall is a small share of the workspace.
pub const DEFAULT_LEAD_BIAS: [f64; 2] = [0.0, 0.5];

/// What a planning run produced (`PlanOutcome<SpatialScene>` in space).
#[derive(Clone, Debug)]
pub struct PlanOutcome<S = crate::scene::Scene> {
    /// The plan, if one was found.
    pub plan: Option<Plan<S>>,
    /// Counts and timings (also inside the plan).
    pub stats: PlanStats,
    /// The tree's edges as polylines, if `record_tree` was set.
    pub tree: Vec<Vec<[f64; 2]>>,
    /// Why no plan was found, if none was.
    pub failure: Option<String>,
}

/// The nearest-neighbour index: a k-d tree, with a linear scan as the fallback should the tree
/// refuse a point (it bounds how many equal coordinates a leaf holds).
struct Neighbours<const K: usize> {
    kd: MutableKdTree<f64, K>,
    keys: Vec<[f64; K]>,
    /// Nodes taken out of the index (see [`RETIRE_AFTER`]).
    retired: Vec<bool>,
    kd_ok: bool,
    w: f64,
    /// The number of position coordinates that lead each key.
    dim: usize,
}

/// A node from which this many extensions in a row made no progress (fewer than three valid
/// samples) is taken out of the nearest-neighbour index: it sits where every edge from it is
/// blocked at once (a reference with momentum towards a wall), and, being nearest to many
/// samples, it would keep drawing the search. The root is never retired.
const RETIRE_AFTER: u8 = 3;

impl<const K: usize> Neighbours<K> {
    fn new(w: f64) -> Self {
        Self { kd: MutableKdTree::default(), keys: Vec::new(), retired: Vec::new(), kd_ok: true, w, dim: K - 2 }
    }

    /// Takes node `i` out of the index (never the root).
    fn retire(&mut self, i: usize) {
        if i == 0 || self.retired[i] {
            return;
        }
        self.retired[i] = true;
        if self.kd_ok {
            self.kd.remove(&self.keys[i], i as u32);
        }
    }

    /// `(x, y, w d_x, w d_y)` (in space `(x, y, z, w d_x, w d_y)`) of a position and a
    /// direction of travel.
    fn key(&self, p: &[f64], d: [f64; 2]) -> [f64; K] {
        let mut k = [0.0; K];
        k[..self.dim].copy_from_slice(&p[..self.dim]);
        k[self.dim] = self.w * d[0];
        k[self.dim + 1] = self.w * d[1];
        k
    }

    fn add(&mut self, k: [f64; K]) {
        if self.kd_ok && self.kd.add(&k, self.keys.len() as u32).is_err() {
            self.kd_ok = false;
        }
        self.keys.push(k);
        self.retired.push(false);
    }

    fn nearest(&self, q: [f64; K]) -> usize {
        if self.kd_ok {
            return self.kd.query(&q).nearest_one::<SquaredEuclidean<f64>>().execute().item as usize;
        }
        let d = |k: &[f64; K]| k.iter().zip(&q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        (0..self.keys.len())
            .filter(|&i| !self.retired[i])
            .min_by(|&a, &b| d(&self.keys[a]).total_cmp(&d(&self.keys[b])))
            .unwrap_or(0)
    }

    /// The node nearest in position alone (direction ignored).
    fn nearest_position(&self, p: &[f64]) -> usize {
        let d = |k: &[f64; K]| (0..self.dim).map(|i| (k[i] - p[i]).powi(2)).sum::<f64>();
        (0..self.keys.len())
            .filter(|&i| !self.retired[i])
            .min_by(|&a, &b| d(&self.keys[a]).total_cmp(&d(&self.keys[b])))
            .unwrap_or(0)
    }
}

/// Plans a path from the problem's start to its goal with the funnel-tree RRT, in the plane
/// or in space.
pub fn plan<G: Geometry>(problem: &Problem<G>, opts: &PlannerOptions) -> Result<PlanOutcome<G::Scene>, PlanningError> {
    // The k-d tree's dimension is a constant: the position's and the direction's two.
    if G::DIMENSION == 2 {
        grow::<G, 4>(problem, opts)
    } else {
        grow::<G, 5>(problem, opts)
    }
}

fn grow<G: Geometry, const K: usize>(
    problem: &Problem<G>,
    opts: &PlannerOptions,
) -> Result<PlanOutcome<G::Scene>, PlanningError> {
    debug_assert_eq!(K, G::DIMENSION + 2);
    opts.validate()?;
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let ng = problem.generators.len();
    let rules = (0..ng).map(|g| SampleRule::new(problem, g, opts.sample_spacing)).collect::<Result<Vec<_>, _>>()?;
    let model = problem.model.as_ref();
    let root = problem.start_reference.clone();
    // The metric's direction weight, in turning radii; a model that does not turn (a point
    // robot) is nearest in position alone.
    let radius = (0..ng)
        .map(|g| {
            let m = model.top_motion(g);
            if m.turn > 0.0 {
                m.speed / m.turn
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    let mut nn = Neighbours::<K>::new(opts.heading_weight * radius);
    let key_of = |x: &[f64]| (G::position(model, x), model.direction(x));
    let (p0, d0) = key_of(&root);
    nn.add(nn.key(p0.as_ref(), d0));
    let mut nodes =
        vec![Node { state: root, time: 0.0, parent: None, generator: problem.start_generator, phases: Vec::new() }];
    let mut fails: Vec<u8> = vec![0];
    let mut stats = PlanStats { seed: opts.seed, planner: "rrt".into(), ..PlanStats::default() };
    let lead_bias = opts.lead_bias.unwrap_or(DEFAULT_LEAD_BIAS[G::DIMENSION - 2]);
    // The lead is for a ball the size of the smallest funnel (the generator most likely to
    // fit a passage), sampled around by that radius.
    let lead_radius = rules.iter().filter_map(|r| r.swept.reach()).fold(f64::INFINITY, f64::min);
    let lead = if lead_bias > 0.0 && lead_radius.is_finite() {
        Lead::<G>::find(problem, lead_radius, opts.max_edge_length, &mut rng)
    } else {
        None
    };
    let mut goal_node = None;
    let mut failure = None;
    // A start whose funnel already lies in the goal still gets a plan of at least one edge:
    // a plan file has at least one step (a reference that never moves is no plan for a car
    // that cannot stand still), so the root is never taken as the goal node itself.
    let mut iter = 0;
    while goal_node.is_none() {
        if iter >= opts.max_iterations {
            failure = Some(format!("no plan within {} samples", opts.max_iterations));
            break;
        }
        if iter % 32 == 0 && opts.cancel.as_ref().is_some_and(CancelFlag::is_cancelled) {
            failure = Some("interrupted".to_string());
            break;
        }
        if iter % 32 == 0 && started.elapsed().as_secs_f64() > opts.time_limit {
            failure = Some(format!("no plan within the time limit of {} s", opts.time_limit));
            break;
        }
        iter += 1;
        let (from, target) = if let Some(l) = lead.as_ref().filter(|_| rng.gen_bool(lead_bias)) {
            let (p, d) = l.sample(lead_radius, &mut rng);
            (nn.nearest(nn.key(p.as_ref(), d)), G::target(p, d))
        } else if rng.gen_bool(opts.goal_bias) {
            let p = G::sample_goal(&problem.goal, &mut rng);
            let i = nn.nearest_position(p.as_ref());
            let s = model.position(&nodes[i].state);
            let q = G::plane_of(p);
            // Approach the goal point from the node, give or take a little.
            let bearing = model.angle_of([q[0] - s[0], q[1] - s[1]]) + 0.3 * (rng.gen::<f64>() - 0.5);
            (i, G::target(p, model.direction_at(bearing)))
        } else {
            let p = G::sample_workspace(&problem.scene, &mut rng);
            let a = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let d = model.direction_at(a);
            (nn.nearest(nn.key(p.as_ref(), d)), G::target(p, d))
        };
        let node = &nodes[from];
        // A change of generator, where the switching test allows it.
        let mut g = node.generator;
        let mut check_start = false;
        if ng > 1 && rng.gen_bool(opts.switch_bias) {
            let h = (g + 1 + rng.gen_range(0..ng - 1)) % ng;
            let admissible = problem.regions[h].contains_state(&node.state, 0.0, 1e-9);
            let ok = admissible
                && can_switch(problem.sections[g].evaluator(), 0.0, problem.sections[h].evaluator(), 0.0, &node.state)
                    .unwrap_or(false);
            if ok {
                g = h;
                check_start = true;
            }
        }
        let steer =
            SteerOptions { max_len: opts.max_edge_length, max_dt: rules[g].max_dt, cruise_speed: opts.cruise_speed };
        let Some(phases) = model.steer(g, &node.state, &target, &steer, &mut rng) else { continue };
        let spec = WalkSpec {
            generator: g,
            rule: &rules[g],
            start: (&node.state, node.time),
            phases: &phases,
            check_start,
            stop_at_goal: true,
        };
        let w = walk(problem, &spec, &mut stats.collision_checks);
        // Keep edges that make some progress: at least a few samples.
        if w.valid_steps < 3 && !w.reached_goal {
            fails[from] += 1;
            if fails[from] >= RETIRE_AFTER {
                nn.retire(from);
            }
            continue;
        }
        fails[from] = 0;
        let kept = truncate(&phases, w.valid_steps);
        let (p, d) = key_of(&w.end);
        nn.add(nn.key(p.as_ref(), d));
        nodes.push(Node { state: w.end, time: w.end_time, parent: Some(from), generator: g, phases: kept });
        fails.push(0);
        if w.reached_goal {
            goal_node = Some(nodes.len() - 1);
        }
    }
    stats.iterations = iter;
    stats.nodes = nodes.len();
    let tree = if opts.record_tree { tree_polylines(problem, &nodes) } else { Vec::new() };
    let Some(goal) = goal_node else {
        stats.planning_ms = started.elapsed().as_secs_f64() * 1e3;
        return Ok(PlanOutcome { plan: None, stats, tree, failure });
    };
    let mut path = Vec::new();
    let mut k = Some(goal);
    while let Some(i) = k {
        path.push(nodes[i].clone());
        k = nodes[i].parent;
    }
    path.reverse();
    stats.duration_before_shortcut = path.last().map_or(0.0, |n| n.time);
    if opts.shortcut {
        path = super::shortcut::shortcut(problem, path, &rules, &mut stats.collision_checks);
    }
    stats.planning_ms = started.elapsed().as_secs_f64() * 1e3;
    let plan = super::assemble::assemble(problem, &path, stats.clone());
    Ok(PlanOutcome { plan: Some(plan), stats, tree, failure: None })
}

/// Every tree edge as a polyline of reference positions (in space, seen from above).
fn tree_polylines<G: Geometry>(problem: &Problem<G>, nodes: &[Node]) -> Vec<Vec<[f64; 2]>> {
    let model = problem.model.as_ref();
    nodes
        .iter()
        .filter_map(|n| {
            let p = n.parent?;
            let mut x = nodes[p].state.clone();
            let mut line = vec![model.position(&x)];
            for ph in &n.phases {
                for _ in 0..ph.steps {
                    model.propagate(&mut x, &ph.input, ph.dt);
                    line.push(model.position(&x));
                }
            }
            Some(line)
        })
        .collect()
}
