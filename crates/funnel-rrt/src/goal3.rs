//! The goal in space: reached when the funnel's 3D cross-section at the final reference lies
//! inside the goal shape ([`inside_shape3`]: exact for a box, sound for a sphere or a vertical
//! cylinder) — the real position is then in the goal whatever the disturbance did.

use crate::collision::{inside_shape3, Ellipsoid};
use crate::scene::Shape3;
use rand::Rng;

/// A goal region in space for the funnel's position cross-section.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialGoal {
    shape: Shape3,
    /// The shape's bounding box `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    bounds: [f64; 6],
}

impl SpatialGoal {
    /// The goal `shape` (validated by the scene: a box, a sphere or a cylinder; a convex hull
    /// holds no funnel, [`inside_shape3`]).
    pub fn new(shape: Shape3) -> Self {
        let bounds = shape.aabb();
        Self { shape, bounds }
    }

    /// True if the point `p` lies in the region's bounding box: a funnel's cross-section holds
    /// its reference's position, so a funnel whose reference is outside the box is not in the
    /// goal — the cheap test before [`Self::reached`]. `false` for a non-finite point.
    #[inline]
    pub fn may_hold(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.bounds[i] && p[i] <= self.bounds[i + 3])
    }

    /// The region's shape.
    pub fn shape(&self) -> &Shape3 {
        &self.shape
    }

    /// True if the cross-section `e` lies inside the goal region.
    #[inline]
    pub fn reached(&self, e: &Ellipsoid) -> bool {
        inside_shape3(e, &self.shape)
    }

    /// The centre of the region's bounding box (the centre of a box, a sphere or a cylinder).
    pub fn center(&self) -> [f64; 3] {
        let b = self.bounds;
        [0.5 * (b[0] + b[3]), 0.5 * (b[1] + b[4]), 0.5 * (b[2] + b[5])]
    }

    /// A point drawn uniformly from the region (rejection from its bounding box; the centre
    /// after 64 misses, which a convex region contains). The centre also for a region whose
    /// bounds are not a finite, non-empty box (which a validated scene does not give).
    pub fn sample(&self, rng: &mut impl Rng) -> [f64; 3] {
        let b = self.bounds;
        if !(b.iter().all(|x| x.is_finite()) && (0..3).all(|i| b[i] <= b[i + 3])) {
            return self.center();
        }
        for _ in 0..64 {
            let p = [0, 1, 2].map(|i| rng.gen_range(b[i]..=b[i + 3]));
            if self.shape.contains(p) {
                return p;
            }
        }
        self.center()
    }

    /// True if some placement of a cross-section shaped like one of `shapes` (translated to the
    /// region's centre, its shape kept) fits: used to refuse a goal smaller than every funnel.
    /// The centre is where a box, a sphere or a cylinder is roomiest.
    pub fn can_hold(&self, shapes: impl IntoIterator<Item = Ellipsoid>) -> bool {
        let c = self.center();
        shapes.into_iter().any(|e| Ellipsoid::new(c, e.shape()).is_some_and(|moved| self.reached(&moved)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn samples_lie_in_the_region_and_the_centre_holds_what_fits() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for shape in [
            Shape3::Box([1.0, -2.0, 0.5, 3.0, 2.0, 1.5]),
            Shape3::Sphere { center: [1.0, 2.0, 3.0], radius: 0.5 },
            Shape3::Cylinder { center: [-1.0, 0.5], radius: 0.4, z: [1.0, 2.0] },
        ] {
            let goal = SpatialGoal::new(shape.clone());
            for _ in 0..200 {
                let p = goal.sample(&mut rng);
                assert!(shape.contains(p), "{shape:?}: {p:?}");
                assert!(goal.may_hold(p));
            }
            let c = goal.center();
            assert!(shape.contains(c));
            assert!(goal.can_hold([Ellipsoid::ball([50.0, 0.0, 0.0], 0.3).unwrap()]), "{shape:?}");
            assert!(!goal.can_hold([Ellipsoid::ball([0.0; 3], 0.6).unwrap()]), "{shape:?}");
            // A needle too long in x, then the same turned upright (for a box or a cylinder
            // of height 1 it is still too long; for the box 2 × 4 × 1 it fits along y).
            let needle = |axes| Ellipsoid::from_axes([0.0; 3], [1.2, 0.1, 0.1], axes).unwrap();
            let along_x = needle([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
            let along_y = needle([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
            assert!(!goal.can_hold([along_x]));
            assert_eq!(goal.can_hold([along_x, along_y]), matches!(shape, Shape3::Box(_)), "{shape:?}");
            assert!(!goal.may_hold([f64::NAN, c[1], c[2]]));
            assert!(!goal.may_hold([c[0], c[1], goal.bounds[5] + 1e-9]));
        }
        let hull = SpatialGoal::new(Shape3::Convex(vec![
            [-9.0, -9.0, -9.0],
            [9.0, -9.0, -9.0],
            [0.0, 9.0, -9.0],
            [0.0, 0.0, 9.0],
        ]));
        assert!(!hull.reached(&Ellipsoid::ball([0.0; 3], 0.1).unwrap()), "a hull is never a goal");
    }
}
