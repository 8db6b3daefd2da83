//! Ellipse against box through parry's generic machinery: the benchmark's reference path.
//!
//! Not used by the planner. In the whitened frame `z = L⁻¹ (y − c)` the ellipse is the unit
//! ball and the box the parallelogram of its four whitened corners; these functions hand that
//! pair to parry, so [`super::intersects_box`] can be measured against what a generic
//! collision library does with the same reduction.

use super::ellipse_box::intersects_box;
use super::Ellipse;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon, SupportMap};

/// The four whitened corners of the box, counter-clockwise (the whitening map has a positive
/// determinant, so the order is kept).
fn whitened_corners(e: &Ellipse, b: &[f64; 4]) -> [Vector; 4] {
    [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]].map(|y| {
        let z = e.whiten(y);
        Vector::new(z[0], z[1])
    })
}

/// True if the ellipse meets the box, by `parry2d_f64::query::intersection_test` between a
/// unit [`Ball`] and the [`ConvexPolygon`] of the whitened corners. **For comparison only.**
///
/// What parry does for this pair: its dispatcher projects the ball's centre on the polygon
/// with GJK (`PointQuery` for support-map shapes) and compares the distance with the radius.
/// The polygon is built per call (two small heap allocations: vertices and normals), as any
/// caller of `intersection_test` on a transformed box must. GJK's termination tolerance makes
/// this path neither exact nor guaranteed conservative at tangency. A non-finite coordinate
/// reports a contact; a degenerate (zero-width) box, which parry refuses as a polygon, falls
/// back to the closed form.
pub fn intersects_box_gjk(e: &Ellipse, b: &[f64; 4]) -> bool {
    if !b.iter().all(|x| x.is_finite()) {
        return true;
    }
    let Some(polygon) = ConvexPolygon::from_convex_polyline_unmodified(whitened_corners(e, b).to_vec()) else {
        return intersects_box(e, b);
    };
    let id = Pose::IDENTITY;
    query::intersection_test(&id, &Ball::new(1.0), &id, &polygon).map_or(true, |r| r.intersecting)
}

/// The whitened box as a parry support map on the stack.
struct WhitenedBox([Vector; 4]);

impl SupportMap for WhitenedBox {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let mut best = self.0[0];
        for &p in &self.0[1..] {
            if p.dot(dir) > best.dot(dir) {
                best = p;
            }
        }
        best
    }
}

/// True if the ellipse meets the box, by parry's GJK between a unit [`Ball`] and the whitened
/// corners as a stack-allocated support map
/// (`query::details::intersection_test_support_map_support_map`). **For comparison only**: the
/// allocation-free GJK, to separate the cost of GJK itself from that of building a
/// `ConvexPolygon`. Same caveats as [`intersects_box_gjk`] on tangency and input.
pub fn intersects_box_gjk_support_map(e: &Ellipse, b: &[f64; 4]) -> bool {
    if !b.iter().all(|x| x.is_finite()) {
        return true;
    }
    let parallelogram = WhitenedBox(whitened_corners(e, b));
    query::details::intersection_test_support_map_support_map(&Pose::IDENTITY, &Ball::new(1.0), &parallelogram)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_closed_form_away_from_tangency() {
        let b = [-1.0, -1.0, 1.0, 1.0];
        let thin = |c: [f64; 2]| Ellipse::new(c, [[1.0, 0.99], [0.99, 1.0]]).unwrap();
        for c in [[0.0, 0.0], [1.5, 1.5], [-1.5, 1.5], [3.0, 0.0], [1.05, -1.05], [0.0, 2.5], [1.8, 1.8]] {
            for e in [thin(c), Ellipse::disc(c, 0.3).unwrap()] {
                let want = intersects_box(&e, &b);
                assert_eq!(intersects_box_gjk(&e, &b), want, "{e:?}");
                assert_eq!(intersects_box_gjk_support_map(&e, &b), want, "{e:?}");
            }
        }
        assert!(intersects_box_gjk(&thin([0.0, 0.0]), &[f64::NAN, 0.0, 1.0, 1.0]));
        assert!(intersects_box_gjk(&thin([0.0, 0.0]), &[0.0, 0.0, 0.0, 1.0]), "degenerate box");
    }
}
