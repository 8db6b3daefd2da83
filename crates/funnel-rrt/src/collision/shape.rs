//! Ellipse against any scene shape: the dispatch of the closed-form contact tests.

use super::{intersects_box, intersects_disc, intersects_polygon, Ellipse};
use crate::scene::Shape;

/// True if the ellipse meets the (closed) shape: [`intersects_box`], [`intersects_polygon`] or
/// [`intersects_disc`]. Exact up to rounding and conservative, like each of them.
#[inline]
pub fn intersects_shape(e: &Ellipse, s: &Shape) -> bool {
    match s {
        Shape::Box(b) => intersects_box(e, b),
        Shape::Polygon(v) => intersects_polygon(e, v),
        Shape::Disc { center, radius } => intersects_disc(e, *center, *radius),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatches_to_the_pairwise_tests() {
        let e = Ellipse::new([0.0, 0.0], [[4.0, 0.0], [0.0, 0.25]]).unwrap();
        // Each shape sits just beyond the vertex (2, 0) or the co-vertex (0, 0.5), then on it.
        for gap in [1e-6, 0.0] {
            let hit = gap == 0.0;
            let boxed = Shape::Box([2.0 + gap, -1.0, 3.0, 1.0]);
            let poly = Shape::Polygon(vec![[-1.0, 0.5 + gap], [1.0, 0.5 + gap], [0.0, 2.0]]);
            let disc = Shape::Disc { center: [2.5 + gap, 0.0], radius: 0.5 };
            for s in [boxed, poly, disc] {
                assert_eq!(intersects_shape(&e, &s), hit, "{s:?}");
            }
        }
    }
}
