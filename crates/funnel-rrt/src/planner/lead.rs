//! A geometric lead for the funnel-tree RRT: a collision-free polyline from the start's
//! position to the goal's centre for a ball of the funnels' size, found by RRT-Connect in the
//! workspace (straight segments, no dynamics), then straightened.
//!
//! The lead only biases where the funnel tree samples its targets (near the lead, moving along
//! it); every edge is still propagated by the reference model and checked funnel by funnel, so
//! a plan never depends on the lead being right. It is what gets a tree through a narrow
//! passage — a window in a wall — that uniform targets find rarely: the window's share of the
//! workspace is small in the plane and smaller in space. Obstacles are taken as present at
//! every time (a lead is a hint, and a conservative one). No lead (`None`) when none is found
//! within the budget; the tree then samples as it would without one.

use crate::geometry::Geometry;
use crate::problem::Problem;
use crate::validity::Validity;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A polyline with its cumulative arc lengths, for sampling along it.
#[derive(Clone, Debug)]
pub(crate) struct Lead<G: Geometry> {
    points: Vec<G::Point>,
    /// `s[k]`: the arc length from the first point to point `k`.
    s: Vec<f64>,
}

/// Attempts of the RRT-Connect search (each one extension of one tree and a connection of the
/// other): a bound on the lead's share of a search.
const ATTEMPTS: usize = 3000;

impl<G: Geometry> Lead<G> {
    /// A lead for a ball of radius `r`, extensions of at most `step`; `None` if none is found in
    /// [`ATTEMPTS`] attempts or the ends are not free.
    pub(crate) fn find(problem: &Problem<G>, r: f64, step: f64, rng: &mut ChaCha8Rng) -> Option<Self> {
        let free = |p: G::Point, checks: &mut u64| {
            G::ball(p, r).is_some_and(|b| {
                G::check(&problem.validity, &b, [f64::NEG_INFINITY, f64::INFINITY], checks) == Validity::Free
            })
        };
        let mut checks = 0;
        let start = G::position(problem.model.as_ref(), &problem.start_reference);
        let goal = G::goal_center(&problem.goal);
        if !(r > 0.0 && step > 0.0 && free(start, &mut checks) && free(goal, &mut checks)) {
            return None;
        }
        let segment_free = |a: G::Point, b: G::Point, checks: &mut u64| {
            let n = (G::distance2(a, b).sqrt() / (0.5 * r)).ceil().max(1.0) as usize;
            (1..=n).all(|k| free(lerp::<G>(a, b, k as f64 / n as f64), checks))
        };
        // Two trees of (point, parent).
        let mut trees: [Vec<(G::Point, usize)>; 2] = [vec![(start, 0)], vec![(goal, 0)]];
        for attempt in 0..ATTEMPTS {
            let (a, b) = if attempt % 2 == 0 { (0, 1) } else { (1, 0) };
            let q = G::sample_workspace(&problem.scene, rng);
            let Some(new) = extend::<G>(&mut trees[a], q, step, &mut |p, q| segment_free(p, q, &mut checks)) else {
                continue;
            };
            // Connect the other tree to the new point, step by step, until it is reached or blocked.
            let target = trees[a][new].0;
            while let Some(k) = extend::<G>(&mut trees[b], target, step, &mut |p, q| segment_free(p, q, &mut checks)) {
                if G::distance2(trees[b][k].0, target) <= 1e-18 {
                    let mut path = chain::<G>(&trees[a], new);
                    let mut other = chain::<G>(&trees[b], k);
                    path.reverse();
                    path.extend(other.drain(..).skip(1));
                    if a == 1 {
                        path.reverse();
                    }
                    let points = straighten::<G>(path, &mut |p, q| segment_free(p, q, &mut checks));
                    return Some(Self::of(points));
                }
            }
        }
        None
    }

    fn of(points: Vec<G::Point>) -> Self {
        let mut s = vec![0.0];
        for w in points.windows(2) {
            let last = *s.last().expect("non-empty");
            s.push(last + G::distance2(w[0], w[1]).sqrt());
        }
        Self { points, s }
    }

    /// A point of the lead drawn uniformly by arc length, moved by a Gaussian of deviation
    /// `sigma` per coordinate, with the lead's direction there (horizontal, unit, or zero).
    pub(crate) fn sample(&self, sigma: f64, rng: &mut ChaCha8Rng) -> (G::Point, [f64; 2]) {
        let total = *self.s.last().expect("non-empty");
        let at = rng.gen_range(0.0..=total.max(0.0));
        let k = self.s.partition_point(|&x| x <= at).clamp(1, self.points.len().max(2) - 1);
        let (a, b) = (self.points[k - 1], self.points.get(k).copied().unwrap_or(self.points[k - 1]));
        let len = self.s.get(k).map_or(0.0, |s| s - self.s[k - 1]);
        let f = if len > 0.0 { ((at - self.s[k - 1]) / len).clamp(0.0, 1.0) } else { 0.0 };
        let p = lerp::<G>(a, b, f);
        let c: Vec<f64> = p.as_ref().iter().map(|x| x + sigma * funnel_core::gaussian(rng)).collect();
        let (pa, pb) = (G::plane_of(a), G::plane_of(b));
        let d = [pb[0] - pa[0], pb[1] - pa[1]];
        let n = d[0].hypot(d[1]);
        (G::point(&c), if n > 1e-12 { [d[0] / n, d[1] / n] } else { [0.0, 0.0] })
    }
}

/// `a + f (b − a)`.
fn lerp<G: Geometry>(a: G::Point, b: G::Point, f: f64) -> G::Point {
    let c: Vec<f64> = a.as_ref().iter().zip(b.as_ref()).map(|(x, y)| x + f * (y - x)).collect();
    G::point(&c)
}

/// Extends `tree` from its point nearest `q` by at most `step` towards `q`, if that segment is
/// free; the new point's index.
fn extend<G: Geometry>(
    tree: &mut Vec<(G::Point, usize)>,
    q: G::Point,
    step: f64,
    segment_free: &mut impl FnMut(G::Point, G::Point) -> bool,
) -> Option<usize> {
    let (i, d2) =
        tree.iter().enumerate().map(|(i, (p, _))| (i, G::distance2(*p, q))).min_by(|a, b| a.1.total_cmp(&b.1))?;
    let d = d2.sqrt();
    if !d.is_finite() || d <= 1e-12 {
        return None;
    }
    let p = tree[i].0;
    let new = if d <= step { q } else { lerp::<G>(p, q, step / d) };
    if !segment_free(p, new) {
        return None;
    }
    tree.push((new, i));
    Some(tree.len() - 1)
}

/// The points from the root of `tree` to node `k`, root last.
fn chain<G: Geometry>(tree: &[(G::Point, usize)], mut k: usize) -> Vec<G::Point> {
    let mut out = vec![tree[k].0];
    while k != 0 {
        k = tree[k].1;
        out.push(tree[k].0);
    }
    out
}

/// The path with every stretch replaced by one segment where that segment is free (greedy,
/// from the start, farthest first).
fn straighten<G: Geometry>(
    path: Vec<G::Point>,
    segment_free: &mut impl FnMut(G::Point, G::Point) -> bool,
) -> Vec<G::Point> {
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let j = (i + 1..path.len()).rev().find(|&j| j == i + 1 || segment_free(path[i], path[j])).unwrap_or(i + 1);
        out.push(path[j]);
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Spatial;
    use crate::scene::AnyScene;
    use rand::SeedableRng;

    #[test]
    fn the_lead_through_the_quadrotors_forest_is_free_and_passes_the_window() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
        let text = std::fs::read_to_string(format!("{root}/examples/scenes/robots/quadrotor_forest3d.json")).unwrap();
        let AnyScene::Spatial(scene) = AnyScene::from_json(&text).unwrap() else { panic!("a 3D scene") };
        let path = format!("{root}/tests/fixtures/robots/quadrotor.json");
        let g = funnel_core::FunnelGenerator::load(std::path::Path::new(&path)).unwrap();
        let problem = Problem::<Spatial>::new(scene, vec![g], Default::default()).unwrap();
        let r = 0.5;
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let lead = Lead::<Spatial>::find(&problem, r, 2.5, &mut rng).expect("a lead");
            let p = &lead.points;
            assert_eq!(p[0], Spatial::position(problem.model.as_ref(), &problem.start_reference));
            assert_eq!(*p.last().unwrap(), Spatial::goal_center(&problem.goal));
            // Every segment free for the ball, checked densely here (a tenth of the radius).
            let mut checks = 0;
            for w in p.windows(2) {
                let n = (Spatial::distance2(w[0], w[1]).sqrt() / (0.1 * r)).ceil() as usize;
                for k in 0..=n {
                    let b = Spatial::ball(lerp::<Spatial>(w[0], w[1], k as f64 / n as f64), 0.97 * r).unwrap();
                    let v = Spatial::check(&problem.validity, &b, [0.0, f64::INFINITY], &mut checks);
                    assert_eq!(v, Validity::Free, "seed {seed}: the lead meets the scene at {:?}", b.center());
                }
            }
            // It passes the wall (x = 25) inside the window: 2 m square round (y, z) = (0, 2.5).
            let cross = p.windows(2).find(|w| w[0][0] < 25.0 && w[1][0] >= 25.0).expect("the lead passes the wall");
            let f = (25.0 - cross[0][0]) / (cross[1][0] - cross[0][0]);
            let q = lerp::<Spatial>(cross[0], cross[1], f);
            assert!(q[1].abs() < 1.0 && (q[2] - 2.5).abs() < 1.0, "seed {seed}: crosses the wall at {q:?}");
        }
    }
}
