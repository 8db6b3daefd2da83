//! The broad phase in 3D: a bounding-volume hierarchy over a 3D scene's obstacles.
//!
//! [`ObstacleIndex3`] mirrors the plane's [`super::ObstacleIndex`]: built once per scene, a query
//! walks parry3d's [`Bvh`] with the ellipsoid's AABB, filters the candidates by time window and
//! runs the narrow phase ([`intersects_shape3`]) on what is left, stopping at the first contact.
//!
//! No allocation per query, for the same reason as in the plane: parry's traversal keeps its
//! pending subtrees in an inline stack of 32 entries, the depth is checked once at build time,
//! and a deeper tree (a pathological layout) is replaced by a linear scan of the AABBs.

use super::{intersects_shape3, Ellipsoid, CONTACT_SLACK};
use crate::scene::{Obstacle3, Shape3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode, TraversalAction};

/// The depth up to which parry's traversal stack stays inline (`SmallVec<[u32; 32]>`).
const INLINE_TRAVERSAL_DEPTH: u32 = 32;

/// The widening of every AABB, relative to its coordinates' magnitude, so that the broad phase
/// passes on every pair the narrow phase accepts within its own slack (a contact found by the
/// brute-force loop is found by the index).
const AABB_SLACK: f64 = 4.0 * CONTACT_SLACK;

/// A 3D scene's obstacles with a bounding-volume hierarchy over their AABBs.
#[derive(Clone, Debug)]
pub struct ObstacleIndex3 {
    obstacles: Vec<Obstacle3>,
    /// `[start, end]` per obstacle; `[−∞, ∞]` for an obstacle that is always present.
    windows: Vec<[f64; 2]>,
    /// The widened AABB `[xmin, ymin, zmin, xmax, ymax, zmax]` per obstacle (for the linear
    /// fallback); NaN for an obstacle without a finite one.
    aabbs: Vec<[f64; 6]>,
    /// The BVH over the obstacles with finite AABBs (leaf `k` is obstacle `leaf_obstacle[k]`);
    /// `None` when there are none, or when it is too deep to walk without allocating.
    bvh: Option<Bvh>,
    /// The obstacle index of each BVH leaf.
    leaf_obstacle: Vec<usize>,
    /// Obstacles without a finite AABB (non-finite coordinates, an empty hull, an inverted box or
    /// height range): always handed to the narrow phase, which answers them conservatively.
    unbounded: Vec<usize>,
}

impl ObstacleIndex3 {
    /// Builds the index over the obstacles (copied into it), in their order: index `i` of a
    /// query's answer is `obstacles[i]`. Works for an empty list (no BVH).
    ///
    /// AABBs: a box is its own, a sphere `center ± radius`, a cylinder
    /// `[x ± r] × [y ± r] × [z₀, z₁]`, a hull the bounds of its points; each is widened by a
    /// relative `4 · CONTACT_SLACK` of its coordinates' magnitude.
    pub fn new(obstacles: &[Obstacle3]) -> Self {
        let windows: Vec<[f64; 2]> =
            obstacles.iter().map(|o| o.time_window.unwrap_or([f64::NEG_INFINITY, f64::INFINITY])).collect();
        let mut aabbs = Vec::with_capacity(obstacles.len());
        let mut unbounded = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            match shape_aabb(&o.shape) {
                Some(b) => aabbs.push(b),
                None => {
                    unbounded.push(i);
                    aabbs.push([f64::NAN; 6]);
                }
            }
        }
        // Dense leaf ids (parry 0.31's `Bvh::from_iter` assumes ids `0..n` for one or two
        // leaves), mapped back to obstacle indices by `leaf_obstacle`.
        let leaf_obstacle: Vec<usize> = (0..aabbs.len()).filter(|&i| !aabbs[i][0].is_nan()).collect();
        let leaves: Vec<Aabb> = leaf_obstacle.iter().map(|&i| to_parry(aabbs[i])).collect();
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

    /// The obstacle with index `i`, as given to [`ObstacleIndex3::new`].
    ///
    /// # Panics
    ///
    /// If `i ≥ self.len()`, like slice indexing; indices come from
    /// [`ObstacleIndex3::first_contact`] or from `0..len()`.
    pub fn obstacle(&self, i: usize) -> &Obstacle3 {
        &self.obstacles[i]
    }

    /// All obstacles, in index order.
    pub fn obstacles(&self) -> &[Obstacle3] {
        &self.obstacles
    }

    /// The index of an obstacle present during `window = [t0, t1]` that the ellipsoid meets, or
    /// `None` if there is none.
    ///
    /// An obstacle with time window `[a, b]` is present iff `a ≤ t1 ∧ t0 ≤ b` (one without a
    /// window always is); the comparison is written so that a NaN in either window counts as
    /// present. Candidates are the obstacles whose AABB meets the ellipsoid's (both widened by
    /// the slack); each present candidate costs one narrow-phase test ([`intersects_shape3`]),
    /// counted in `*checks`. The walk stops at the first contact, so the answer is *some*
    /// contact, not necessarily the lowest index. Exact or conservative like the narrow phase:
    /// `Some` whenever the brute-force loop over all obstacles finds a contact. No heap
    /// allocation.
    pub fn first_contact(&self, e: &Ellipsoid, window: [f64; 2], checks: &mut u64) -> Option<usize> {
        let mut narrow = |i: usize| -> bool {
            let [a, b] = self.windows[i];
            if a > window[1] || window[0] > b {
                return false;
            }
            *checks += 1;
            intersects_shape3(e, &self.obstacles[i].shape)
        };
        if let Some(&i) = self.unbounded.iter().find(|&&i| narrow(i)) {
            return Some(i);
        }
        let q = widened(e.aabb());
        let Some(bvh) = &self.bvh else {
            // No tree: either nothing is bounded, or the tree is too deep to walk inline.
            return (0..self.aabbs.len()).find(|&i| {
                let b = self.aabbs[i];
                (0..3).all(|k| b[k] <= q[k + 3] && q[k] <= b[k + 3]) && narrow(i)
            });
        };
        let query = BvhNode::leaf(to_parry(q), 0);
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

fn to_parry(b: [f64; 6]) -> Aabb {
    Aabb::new(Vector::new(b[0], b[1], b[2]), Vector::new(b[3], b[4], b[5]))
}

/// Widens `[xmin, ymin, zmin, xmax, ymax, zmax]` by `AABB_SLACK` times the magnitude of its
/// coordinates.
fn widened(b: [f64; 6]) -> [f64; 6] {
    let m = AABB_SLACK * (0..3).map(|k| b[k].abs().max(b[k + 3].abs()) + (b[k + 3] - b[k])).sum::<f64>();
    [b[0] - m, b[1] - m, b[2] - m, b[3] + m, b[4] + m, b[5] + m]
}

/// A shape's widened AABB, or `None` if it has no finite one.
fn shape_aabb(s: &Shape3) -> Option<[f64; 6]> {
    let b = match s {
        Shape3::Box(b) => *b,
        Shape3::Sphere { center: c, radius } => {
            let r = radius.max(0.0);
            [c[0] - r, c[1] - r, c[2] - r, c[0] + r, c[1] + r, c[2] + r]
        }
        Shape3::Cylinder { center: c, radius, z } => {
            let r = radius.max(0.0);
            [c[0] - r, c[1] - r, z[0], c[0] + r, c[1] + r, z[1]]
        }
        Shape3::Convex(points) => points.iter().fold(
            [f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY],
            |b, p| [b[0].min(p[0]), b[1].min(p[1]), b[2].min(p[2]), b[3].max(p[0]), b[4].max(p[1]), b[5].max(p[2])],
        ),
    };
    // `min`/`max` skip a NaN point and a NaN radius: checked here. An empty hull keeps its
    // infinite start and is refused by the first test; an inverted box or height range, which
    // the narrow phase answers as a contact, would never be a BVH candidate and is refused too.
    let finite = b.iter().all(|x| x.is_finite())
        && (0..3).all(|k| b[k] <= b[k + 3])
        && match s {
            Shape3::Convex(points) => points.iter().flatten().all(|x| x.is_finite()),
            Shape3::Sphere { radius, .. } | Shape3::Cylinder { radius, .. } => radius.is_finite(),
            Shape3::Box(_) => true,
        };
    finite.then(|| widened(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(b: [f64; 6], w: Option<[f64; 2]>) -> Obstacle3 {
        Obstacle3 { shape: Shape3::Box(b), time_window: w }
    }

    #[test]
    fn empty_scene_has_no_contact() {
        let index = ObstacleIndex3::new(&[]);
        let mut checks = 0;
        assert!(index.is_empty());
        assert_eq!(index.len(), 0);
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None);
        assert_eq!(checks, 0);
    }

    #[test]
    fn finds_the_contact_and_respects_time_windows() {
        let obstacles = vec![
            boxed([10.0, 10.0, 10.0, 11.0, 11.0, 11.0], None),
            boxed([-1.0, -1.0, -1.0, 1.0, 1.0, 1.0], Some([2.0, 3.0])),
            Obstacle3 { shape: Shape3::Sphere { center: [0.0, 3.0, 0.0], radius: 0.5 }, time_window: None },
            Obstacle3 {
                shape: Shape3::Convex(vec![[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.5, 1.0, 0.0], [5.5, 0.5, 1.0]]),
                time_window: None,
            },
            Obstacle3 {
                shape: Shape3::Cylinder { center: [0.0, -5.0], radius: 0.5, z: [0.0, 2.0] },
                time_window: None,
            },
        ];
        let index = ObstacleIndex3::new(&obstacles);
        assert_eq!(index.len(), 5);
        assert_eq!(index.obstacle(3), &obstacles[3]);
        assert_eq!(index.obstacles(), &obstacles[..]);
        let e = Ellipsoid::ball([0.0; 3], 0.5).unwrap();
        let mut checks = 0;
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None, "box 1 absent");
        assert_eq!(checks, 0, "the absent box is filtered before the narrow phase");
        assert_eq!(index.first_contact(&e, [1.0, 2.0], &mut checks), Some(1), "windows touch");
        assert_eq!(checks, 1);
        let up = Ellipsoid::ball([0.0, 2.0, 0.0], 0.6).unwrap();
        assert_eq!(index.first_contact(&up, [0.0, 1.0], &mut checks), Some(2));
        let below = Ellipsoid::new([5.5, 0.5, -0.5], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.01]]).unwrap();
        assert_eq!(index.first_contact(&below, [0.0, 1.0], &mut checks), None, "just below the tetrahedron");
        let below = Ellipsoid::new([5.5, 0.5, -0.5], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.36]]).unwrap();
        assert_eq!(index.first_contact(&below, [0.0, 1.0], &mut checks), Some(3));
        let side = Ellipsoid::ball([0.0, -4.0, 1.0], 0.6).unwrap();
        assert_eq!(index.first_contact(&side, [0.0, 1.0], &mut checks), Some(4));
        assert_eq!(index.first_contact(&e, [f64::NAN, f64::NAN], &mut checks), Some(1), "NaN window: present");
    }

    #[test]
    fn unbounded_obstacles_are_always_tested() {
        let obstacles = vec![
            boxed([f64::NAN, 0.0, 0.0, 1.0, 1.0, 1.0], None),
            Obstacle3 { shape: Shape3::Convex(vec![]), time_window: None },
        ];
        let index = ObstacleIndex3::new(&obstacles);
        let e = Ellipsoid::ball([50.0, 50.0, 50.0], 0.5).unwrap();
        let mut checks = 0;
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(0), "NaN box: a contact");
        let index = ObstacleIndex3::new(&obstacles[1..]);
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), None, "empty hull: none");
        let nan_sphere = Obstacle3 { shape: Shape3::Sphere { center: [0.0; 3], radius: f64::NAN }, time_window: None };
        let index = ObstacleIndex3::new(&[nan_sphere]);
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(0), "NaN radius: a contact");
        let inverted =
            Obstacle3 { shape: Shape3::Cylinder { center: [0.0, 0.0], radius: 1.0, z: [1.0, 0.0] }, time_window: None };
        let index = ObstacleIndex3::new(&[inverted.clone(), boxed([0.0, 0.0, 1.0, 1.0, 1.0, 0.0], None)]);
        assert!(intersects_shape3(&e, &inverted.shape), "the narrow phase's conservative answer");
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(0), "inverted: as the narrow phase says");
        // Mixed with bounded obstacles, whose BVH leaves keep their obstacle indices.
        let mixed = [
            obstacles[1].clone(),
            boxed([49.0, 49.0, 49.0, 49.8, 49.8, 49.8], None),
            boxed([0.0, 0.0, 0.0, 1.0, 1.0, 1.0], None),
        ];
        let index = ObstacleIndex3::new(&mixed);
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(1));
        let e = Ellipsoid::ball([1.5, 0.5, 0.5], 0.6).unwrap();
        assert_eq!(index.first_contact(&e, [0.0, 1.0], &mut checks), Some(2));
    }

    #[test]
    fn a_single_obstacle_builds_a_partial_root() {
        let index = ObstacleIndex3::new(&[boxed([0.0, 0.0, 0.0, 1.0, 1.0, 1.0], None)]);
        let mut checks = 0;
        let at = |x: f64| Ellipsoid::ball([x, 0.5, 0.5], 0.3).unwrap();
        assert_eq!(index.first_contact(&at(1.2), [0.0, 0.0], &mut checks), Some(0));
        assert_eq!(index.first_contact(&at(1.4), [0.0, 0.0], &mut checks), None);
    }
}
