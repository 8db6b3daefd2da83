//! Ellipsoid against any 3D scene shape: the dispatch of the contact tests.

use super::{intersects_box3, intersects_convex, intersects_cylinder, intersects_sphere, Ellipsoid};
use crate::scene::Shape3;

/// True if the ellipsoid meets the (closed) shape: [`intersects_box3`], [`intersects_sphere`],
/// [`intersects_cylinder`] or [`intersects_convex`]. Exact or conservative, like each of them: a
/// contact that is not there may be reported within a rounding margin (for cylinders and hulls
/// within GJK's tolerance), a contact that is there never missed.
#[inline]
pub fn intersects_shape3(e: &Ellipsoid, s: &Shape3) -> bool {
    match s {
        Shape3::Box(b) => intersects_box3(e, b),
        Shape3::Sphere { center, radius } => intersects_sphere(e, *center, *radius),
        Shape3::Cylinder { center, radius, z } => intersects_cylinder(e, *center, *radius, *z),
        Shape3::Convex(points) => intersects_convex(e, points),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatches_to_the_pairwise_tests() {
        // Semi-axes (2, 0.5, 1) along x, y, z; each shape sits just beyond a vertex, then on it.
        let e = Ellipsoid::new([0.0; 3], [[4.0, 0.0, 0.0], [0.0, 0.25, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        for gap in [1e-6, 0.0] {
            let hit = gap == 0.0;
            let shapes = [
                Shape3::Box([2.0 + gap, -1.0, -1.0, 3.0, 1.0, 1.0]),
                Shape3::Sphere { center: [0.0, 1.0 + gap, 0.0], radius: 0.5 },
                Shape3::Cylinder { center: [0.0, 0.0], radius: 0.3, z: [1.0 + gap, 2.0] },
                Shape3::Convex(vec![
                    [-1.0, -1.0, -1.0 - gap],
                    [1.0, -1.0, -1.0 - gap],
                    [0.0, 1.0, -1.0 - gap],
                    [0.0, 0.0, -3.0],
                ]),
            ];
            for s in shapes {
                assert_eq!(intersects_shape3(&e, &s), hit, "{s:?}");
            }
        }
    }
}
