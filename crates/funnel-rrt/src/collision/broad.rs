//! The broad phase: a bounding-volume hierarchy over a scene's obstacles.
//!
//! [`ObstacleIndex`] is built once per scene. A query walks parry's [`Bvh`] with the ellipse's
//! AABB, filters the candidates by time window and runs the closed-form narrow phase
//! ([`intersects_shape`]) on what is left, stopping at the first contact.
//!
//! No allocation per query: parry's [`Bvh::traverse`] keeps its pending subtrees in an inline
//! stack of 32 entries, and a depth-first walk never holds more pending subtrees than the tree
//! has levels, so the index checks the depth once at build time. A tree deeper than 32 levels
//! (a pathological layout; 1000 obstacles build a tree of about 20) is not walked: the index
//! then scans the obstacles' AABBs linearly, which is just as exact and allocation-free.

use super::{intersects_shape, Ellipse, CONTACT_SLACK};
use crate::scene::{Obstacle, Shape};
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Vector;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode, TraversalAction};

/// The depth up to which parry's traversal stack stays inline (`SmallVec<[u32; 32]>`).
const INLINE_TRAVERSAL_DEPTH: u32 = 32;

/// The widening of every AABB, relative to its coordinates' magnitude, so that the broad phase
/// passes on every pair the narrow phase accepts within its own slack (a contact found by the
/// brute-force loop is found by the index).
const AABB_SLACK: f64 = 4.0 * CONTACT_SLACK;

/// A scene's obstacles with a bounding-volume hierarchy over their AABBs.
#[derive(Clone, Debug)]
pub struct ObstacleIndex {
    obstacles: Vec<Obstacle>,
    /// `[start, end]` per obstacle; `[−∞, ∞]` for an obstacle that is always present.
    windows: Vec<[f64; 2]>,
    /// The widened AABB `[xmin, ymin, xmax, ymax]` per obstacle (for the linear fallback).
    aabbs: Vec<[f64; 4]>,
    /// The BVH over the obstacles with finite AABBs (leaf `k` is obstacle `leaf_obstacle[k]`);
    /// `None` when there are none, or when it is too deep to walk without allocating.
    bvh: Option<Bvh>,
    /// The obstacle index of each BVH leaf.
    leaf_obstacle: Vec<usize>,
    /// Obstacles without a finite AABB (non-finite coordinates, an empty polygon): always
    /// handed to the narrow phase, which answers them conservatively.
    unbounded: Vec<usize>,
}

impl ObstacleIndex {
    /// Builds the index over the obstacles (copied into it), in their order: index `i` of a
    /// query's answer is `obstacles[i]`. Works for an empty list (no BVH).
    ///
    /// AABBs: a box is its own, a polygon the bounds of its vertices, a disc `center ± radius`;
    /// each is widened by a relative `4 · CONTACT_SLACK` of its coordinates' magnitude.
    pub fn new(obstacles: &[Obstacle]) -> Self {
        let windows: Vec<[f64; 2]> =
            obstacles.iter().map(|o| o.time_window.unwrap_or([f64::NEG_INFINITY, f64::INFINITY])).collect();
        let mut aabbs = Vec::with_capacity(obstacles.len());
        let mut unbounded = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            match shape_aabb(&o.shape) {
                Some(b) => aabbs.push(b),
                None => {
                    unbounded.push(i);
                    aabbs.push([f64::NAN; 4]);
                }
            }
        }
        // Dense leaf ids (parry 0.31's `Bvh::from_iter` assumes ids `0..n` for one or two
        // leaves), mapped back to obstacle indices by `leaf_obstacle`.
        let leaf_obstacle: Vec<usize> = (0..aabbs.len()).filter(|&i| !aabbs[i][0].is_nan()).collect();
        let leaves: Vec<Aabb> = leaf_obstacle
            .iter()
            .map(|&i| {
                let b = aabbs[i];
                Aabb::new(Vector::new(b[0], b[1]), Vector::new(b[2], b[3]))
            })
            .collect();
        let bvh = (!leaves.is_empty())
            .then(|| Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves))
            .filter(|bvh| bvh.subtree_depth(0) <= INLINE_TRAVERSAL_DEPTH);
        Self { obstacles: obstacles.to_vec(), windows, aabbs, bvh, leaf_obstacle, unbounded }
    }

    /// The number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// True if the scene has no obstacle.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The obstacle with index `i`, as given to [`ObstacleIndex::new`].
    ///
    /// # Panics
    ///
    /// If `i ≥ self.len()`, like slice indexing; indices come from
    /// [`ObstacleIndex::first_contact`] or from `0..len()`.
    pub fn obstacle(&self, i: usize) -> &Obstacle {
        &self.obstacles[i]
    }

    /// All obstacles, in index order.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The index of an obstacle present during `window = [t0, t1]` that the ellipse meets, or
    /// `None` if there is none.
    ///
    /// An obstacle with time window `[a, b]` is present iff `a ≤ t1 ∧ t0 ≤ b` (one without a
    /// window always is); the comparison is written so that a NaN in either window counts as
    /// present. Candidates are the obstacles whose AABB meets the ellipse's (both widened by
    /// the slack); each present candidate costs one narrow-phase test ([`intersects_shape`]),
    /// counted in `*checks`. The walk stops at the first contact, so the answer is *some*
    /// contact, not necessarily the lowest index. Exact and conservative like the narrow
    /// phase: `Some` whenever the brute-force loop over all obstacles finds a contact. No heap
    /// allocation (see the module documentation).
    pub fn first_contact(&self, e: &Ellipse, window: [f64; 2], checks: &mut u64) -> Option<usize> {
        let mut narrow = |i: usize| -> bool {
            let [a, b] = self.windows[i];
            if a > window[1] || window[0] > b {
                return false;
            }
            *checks += 1;
            intersects_shape(e, &self.obstacles[i].shape)
        };
        if let Some(&i) = self.unbounded.iter().find(|&&i| narrow(i)) {
            return Some(i);
        }
        let q = ellipse_aabb(e);
        let Some(bvh) = &self.bvh else {
            // No tree: either nothing is bounded, or the tree is too deep to walk inline.
            return (0..self.aabbs.len()).find(|&i| {
                let b = self.aabbs[i];
                b[0] <= q[2] && q[0] <= b[2] && b[1] <= q[3] && q[1] <= b[3] && narrow(i)
            });
        };
        let query = BvhNode::leaf(Aabb::new(Vector::new(q[0], q[1]), Vector::new(q[2], q[3])), 0);
        let mut contact = None;
        bvh.traverse(|node| {
            if !node.intersects(&query) {
                return TraversalAction::Prune;
            }
            if let Some(leaf) = node.leaf_data() {
                let i = self.leaf_obstacle[leaf as usize];
                if narrow(i) {
                    contact = Some(i);
                    return TraversalAction::EarlyExit;
                }
            }
            TraversalAction::Continue
        });
        contact
    }
}

/// Widens `[xmin, ymin, xmax, ymax]` by `AABB_SLACK` times the magnitude of its coordinates.
fn widened(b: [f64; 4]) -> [f64; 4] {
    let m = AABB_SLACK * (b[0].abs().max(b[2].abs()) + b[1].abs().max(b[3].abs()) + (b[2] - b[0]) + (b[3] - b[1]));
    [b[0] - m, b[1] - m, b[2] + m, b[3] + m]
}

/// The ellipse's AABB, widened. The ellipse's numbers are finite (it validates them).
fn ellipse_aabb(e: &Ellipse) -> [f64; 4] {
    widened(e.aabb())
}

/// A shape's widened AABB, or `None` if it has no finite one.
fn shape_aabb(s: &Shape) -> Option<[f64; 4]> {
    let b = match s {
        Shape::Box(b) => *b,
        Shape::Polygon(v) => {
            v.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
                [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
            })
        }
        Shape::Disc { center, radius } => {
            let r = radius.max(0.0);
            [center[0] - r, center[1] - r, center[0] + r, center[1] + r]
        }
    };
    // Also refuses a NaN vertex that min/max skipped, through the polygon check below.
    let finite = b.iter().all(|x| x.is_finite())
        && match s {
            Shape::Polygon(v) => v.iter().flatten().all(|x| x.is_finite()),
            Shape::Disc { radius, .. } => radius.is_finite(),
            Shape::Box(_) => true,
        };
    finite.then(|| widened(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(b: [f64; 4], w: Option<[f64; 2]>) -> Obstacle {
        Obstacle { shape: Shape::Box(b), time_window: w }
    }

    #[test]
    fn empty_scene_has_no_contact() {
        let index = ObstacleIndex::new(&[]);
        let mut checks = 0;
        assert!(index.is_empty());
        assert_eq!(index.len(), 0);
        let e = Ellipse::disc([0.0, 0.0], 1.0).unwrap();
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None);
        assert_eq!(checks, 0);
    }

    #[test]
    fn finds_the_contact_and_respects_time_windows() {
        let obstacles = vec![
            boxed([10.0, 10.0, 11.0, 11.0], None),
            boxed([-1.0, -1.0, 1.0, 1.0], Some([2.0, 3.0])),
            Obstacle { shape: Shape::Disc { center: [0.0, 3.0], radius: 0.5 }, time_window: None },
            Obstacle { shape: Shape::Polygon(vec![[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]), time_window: None },
        ];
        let index = ObstacleIndex::new(&obstacles);
        assert_eq!(index.len(), 4);
        assert_eq!(index.obstacle(3), &obstacles[3]);
        let e = Ellipse::disc([0.0, 0.0], 0.5).unwrap();
        let mut checks = 0;
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None, "box 1 absent");
        assert_eq!(checks, 0, "the absent box is filtered before the narrow phase");
        assert_eq!(index.first_contact(&e, [1.0, 2.0], &mut checks), Some(1), "windows touch");
        assert_eq!(checks, 1);
        let up = Ellipse::disc([0.0, 2.0], 0.6).unwrap();
        assert_eq!(index.first_contact(&up, [0.0, 1.0], &mut checks), Some(2));
        let right = Ellipse::new([5.5, -0.5], [[1.0, 0.0], [0.0, 0.01]]).unwrap();
        assert_eq!(index.first_contact(&right, [0.0, 1.0], &mut checks), None, "just below the triangle");
        let right = Ellipse::new([5.5, -0.5], [[1.0, 0.0], [0.0, 0.36]]).unwrap();
        assert_eq!(index.first_contact(&right, [0.0, 1.0], &mut checks), Some(3));
        assert_eq!(index.first_contact(&e, [f64::NAN, f64::NAN], &mut checks), Some(1), "NaN window: present");
    }

    #[test]
    fn unbounded_obstacles_are_always_tested() {
        let obstacles =
            vec![boxed([f64::NAN, 0.0, 1.0, 1.0], None), Obstacle { shape: Shape::Polygon(vec![]), time_window: None }];
        let index = ObstacleIndex::new(&obstacles);
        let e = Ellipse::disc([50.0, 50.0], 0.5).unwrap();
        let mut checks = 0;
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(0), "NaN box: a contact");
        let index = ObstacleIndex::new(&obstacles[1..]);
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None, "empty polygon: none");
        // Mixed with bounded obstacles, whose BVH leaves keep their obstacle indices.
        let mixed = [obstacles[1].clone(), boxed([49.0, 49.0, 49.8, 49.8], None), boxed([0.0, 0.0, 1.0, 1.0], None)];
        let index = ObstacleIndex::new(&mixed);
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(1));
        let e = Ellipse::disc([1.5, 0.5], 0.6).unwrap();
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(2));
    }

    #[test]
    fn a_single_obstacle_builds_a_partial_root() {
        let index = ObstacleIndex::new(&[boxed([0.0, 0.0, 1.0, 1.0], None)]);
        let mut checks = 0;
        assert_eq!(index.first_contact(&Ellipse::disc([1.2, 0.5], 0.3).unwrap(), [0.0, 0.0], &mut checks), Some(0));
        assert_eq!(index.first_contact(&Ellipse::disc([1.4, 0.5], 0.3).unwrap(), [0.0, 0.0], &mut checks), None);
    }
}
