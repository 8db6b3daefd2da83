//! The goal: reached when the funnel at the final reference lies inside the goal region — the
//! real state is then in the goal whatever the disturbance did, not merely the reference.

use crate::collision::{inside_shape, Ellipse};
use crate::scene::Shape;
use rand::Rng;

/// A goal region for the funnel's position cross-section.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalRegion {
    shape: Shape,
    bounds: [f64; 4],
}

impl GoalRegion {
    /// The goal `shape` (validated by the scene).
    pub fn new(shape: Shape) -> Self {
        let bounds = match &shape {
            Shape::Box(b) => *b,
            Shape::Polygon(v) => {
                v.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
                    [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
                })
            }
            Shape::Disc { center, radius } => {
                [center[0] - radius, center[1] - radius, center[0] + radius, center[1] + radius]
            }
        };
        Self { shape, bounds }
    }

    /// True if the point `p` lies in the region's bounding box: a funnel's cross-section holds
    /// its reference's position (`V̂(0) < β`), so a funnel whose reference is outside the box is
    /// not in the goal — the cheap test the planners make before [`Self::reached`].
    #[inline]
    pub fn may_hold(&self, p: [f64; 2]) -> bool {
        p[0] >= self.bounds[0] && p[0] <= self.bounds[2] && p[1] >= self.bounds[1] && p[1] <= self.bounds[3]
    }

    /// The region's shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// True if the cross-section `e` lies inside the goal region.
    #[inline]
    pub fn reached(&self, e: &Ellipse) -> bool {
        inside_shape(e, &self.shape)
    }

    /// The centre of the region's bounding box.
    pub fn center(&self) -> [f64; 2] {
        [0.5 * (self.bounds[0] + self.bounds[2]), 0.5 * (self.bounds[1] + self.bounds[3])]
    }

    /// A point drawn uniformly from the region (rejection from its bounding box; the centre
    /// after 64 misses, which a convex region contains).
    pub fn sample(&self, rng: &mut impl Rng) -> [f64; 2] {
        for _ in 0..64 {
            let p = [rng.gen_range(self.bounds[0]..=self.bounds[2]), rng.gen_range(self.bounds[1]..=self.bounds[3])];
            if self.shape.contains(p) {
                return p;
            }
        }
        self.center()
    }

    /// True if some placement of a cross-section shaped like `e` (translated, with its shape
    /// rotated by any of `headings` given as shapes) fits: used to refuse a goal smaller than
    /// every funnel. Tries the region's centre, which is where a convex region is roomiest
    /// for boxes and discs.
    pub fn can_hold(&self, shapes: impl IntoIterator<Item = Ellipse>) -> bool {
        let c = self.center();
        shapes.into_iter().any(|e| Ellipse::new(c, e.shape()).is_some_and(|moved| self.reached(&moved)))
    }
}
