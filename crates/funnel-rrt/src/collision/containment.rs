//! The ellipse *inside* a shape: the workspace bounds and the goal region.
//!
//! Containment is conservative the other way round from contact: a test may answer "not
//! inside" for an ellipse that is inside by less than the rounding margin, never "inside" for
//! one that is not. Each test demands its inequality with the relative margin
//! [`CONTACT_SLACK`]; non-finite input answers `false`.

use super::{Ellipse, CONTACT_SLACK};
use crate::scene::Shape;

/// True if the ellipse lies in the closed box `b = [xmin, ymin, xmax, ymax]`.
///
/// Exact: `E ⊆ B ⇔ AABB(E) ⊆ B`, because the AABB of an ellipse touches it on all four sides
/// (half-widths `√Σ₀₀`, `√Σ₁₁`). Decided as `c_x − xmin ≥ (1 + CONTACT_SLACK) √Σ₀₀` and so on,
/// with the gap computed first so that its rounding is relative.
pub fn inside_box(e: &Ellipse, b: &[f64; 4]) -> bool {
    if !b.iter().all(|x| x.is_finite()) {
        return false;
    }
    let [cx, cy] = e.center();
    let [hx, hy] = e.half_widths();
    let (hx, hy) = (hx * (1.0 + CONTACT_SLACK), hy * (1.0 + CONTACT_SLACK));
    cx - b[0] >= hx && b[2] - cx >= hx && cy - b[1] >= hy && b[3] - cy >= hy
}

/// True if the ellipse lies in the closed convex polygon with the given counter-clockwise
/// vertices.
///
/// Exact: the polygon is `⋂ᵢ { y : nᵢ·y ≤ nᵢ·vᵢ }` with the outward edge normals
/// `nᵢ = (eᵢ,y, −eᵢ,x)`, `eᵢ = vᵢ₊₁ − vᵢ`, and `E` lies in a half-plane iff its support does:
/// `nᵢ·(vᵢ − c) ≥ √(nᵢᵀ Σ nᵢ)`. Each inequality is demanded with the margin
/// `CONTACT_SLACK · (√(nᵢᵀ Σ nᵢ) + |nᵢ,x dₓ| + |nᵢ,y d_y|)`, `d = vᵢ − c`, which covers the
/// rounding of the dot product. Fewer than three vertices, a clockwise order (no ellipse lies
/// on the outer side of every edge) or a non-finite coordinate answer `false`.
pub fn inside_polygon(e: &Ellipse, vertices: &[[f64; 2]]) -> bool {
    let n = vertices.len();
    if n < 3 {
        return false;
    }
    let c = e.center();
    let [[s00, s01], [_, s11]] = e.shape();
    (0..n).all(|i| {
        let (v, w) = (vertices[i], vertices[(i + 1) % n]);
        let normal = [w[1] - v[1], v[0] - w[0]];
        let d = [v[0] - c[0], v[1] - c[1]];
        let (nd0, nd1) = (normal[0] * d[0], normal[1] * d[1]);
        let spread = (s00 * normal[0] * normal[0] + 2.0 * s01 * normal[0] * normal[1] + s11 * normal[1] * normal[1])
            .max(0.0)
            .sqrt();
        // A NaN anywhere fails the comparison: not inside.
        nd0 + nd1 - spread >= CONTACT_SLACK * (spread + nd0.abs() + nd1.abs())
    })
}

/// True if the ellipse lies in the closed disc with the given centre and radius.
///
/// Sound but *conservative*, not exact: it decides `|c − p| + a ≤ r` (`a` the major
/// semi-axis) with the relative margin, i.e. `E ⊆ B(c, a) ⊆ B(p, r)`. The exact condition is
/// `max_{y ∈ E} |y − p| ≤ r`, which is smaller than `|c − p| + a` unless `c − p` lies along the
/// major axis (or vanishes); the loss is second order in `|c − p|` across the major axis. A
/// non-finite centre or radius answers `false`.
pub fn inside_disc(e: &Ellipse, center: [f64; 2], radius: f64) -> bool {
    if !(center[0].is_finite() && center[1].is_finite() && radius.is_finite()) {
        return false;
    }
    let c = e.center();
    let (a, _, _) = e.principal_axes();
    ((c[0] - center[0]).hypot(c[1] - center[1]) + a) * (1.0 + CONTACT_SLACK) <= radius
}

/// True if the ellipse lies in the shape: [`inside_box`], [`inside_polygon`] or [`inside_disc`].
pub fn inside_shape(e: &Ellipse, s: &Shape) -> bool {
    match s {
        Shape::Box(b) => inside_box(e, b),
        Shape::Polygon(v) => inside_polygon(e, v),
        Shape::Disc { center, radius } => inside_disc(e, *center, *radius),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotated(center: [f64; 2], a: f64, b: f64, angle: f64) -> Ellipse {
        Ellipse::from_axes(center, a, b, angle).unwrap()
    }

    #[test]
    fn inside_the_box_up_to_touching_from_within() {
        let b = [-1.0, -1.0, 1.0, 1.0];
        assert!(inside_box(&rotated([0.0, 0.0], 0.5, 0.1, 0.4), &b));
        // Touching the right side from within: refused by the margin only when it crosses.
        let e = Ellipse::disc([0.5, 0.0], 0.5 - 1e-7).unwrap();
        assert!(inside_box(&e, &b));
        let e = Ellipse::disc([0.5, 0.0], 0.5 + 1e-12).unwrap();
        assert!(!inside_box(&e, &b));
        // A thin ellipse along the diagonal reaches a corner although its centre is central.
        assert!(!inside_box(&rotated([0.0, 0.0], 1.45, 1e-3, std::f64::consts::FRAC_PI_4), &b));
        assert!(inside_box(&rotated([0.0, 0.0], 1.41, 1e-3, std::f64::consts::FRAC_PI_4), &b));
        assert!(!inside_box(&e, &[-1.0, -1.0, f64::INFINITY, 1.0]));
    }

    #[test]
    fn inside_the_polygon_through_support_functions() {
        let tri = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]];
        // The incircle of the right triangle with legs 4: radius 4 − 2√2, centre (r, r).
        let r = 4.0 - 2.0 * std::f64::consts::SQRT_2;
        assert!(inside_polygon(&Ellipse::disc([r, r], r * (1.0 - 1e-7)).unwrap(), &tri));
        assert!(!inside_polygon(&Ellipse::disc([r, r], r * (1.0 + 1e-7)).unwrap(), &tri));
        // A needle along the hypotenuse, just inside it.
        let needle = rotated([2.0 - 0.01, 2.0 - 0.01], 2.0, 1e-3, -std::f64::consts::FRAC_PI_4);
        assert!(inside_polygon(&needle, &tri));
        let too_long = rotated([2.0 - 0.01, 2.0 - 0.01], 2.9, 1e-3, -std::f64::consts::FRAC_PI_4);
        assert!(!inside_polygon(&too_long, &tri));
        // Clockwise, degenerate and non-finite vertex lists.
        let cw = [tri[2], tri[1], tri[0]];
        assert!(!inside_polygon(&Ellipse::disc([1.0, 1.0], 0.1).unwrap(), &cw));
        assert!(!inside_polygon(&Ellipse::disc([1.0, 1.0], 0.1).unwrap(), &tri[..2]));
        assert!(!inside_polygon(&Ellipse::disc([1.0, 1.0], 0.1).unwrap(), &[[0.0, 0.0], [f64::NAN, 0.0], [0.0, 4.0]]));
    }

    #[test]
    fn inside_the_disc_is_sound() {
        let e = rotated([1.0, 0.0], 1.0, 0.2, 0.0);
        assert!(inside_disc(&e, [0.0, 0.0], 2.0 + 1e-6), "along the major axis the bound is exact");
        assert!(!inside_disc(&e, [0.0, 0.0], 2.0 - 1e-6));
        assert!(!inside_disc(&e, [0.0, 0.0], f64::NAN));
        // Sound on samples: whatever it accepts has every boundary point in the disc.
        let e = rotated([0.3, -0.2], 1.0, 0.3, 1.1);
        let r = 1.0 + 0.3f64.hypot(0.2) + 1e-6;
        assert!(inside_disc(&e, [0.0, 0.0], r));
        for k in 0..360 {
            let t = (k as f64).to_radians();
            let (s, c) = 1.1f64.sin_cos();
            let (x, y) = (t.cos(), 0.3 * t.sin());
            let p = [0.3 + c * x - s * y, -0.2 + s * x + c * y];
            assert!(p[0].hypot(p[1]) <= r);
        }
    }

    #[test]
    fn inside_shape_dispatches() {
        let e = Ellipse::disc([0.0, 0.0], 0.5).unwrap();
        assert!(inside_shape(&e, &Shape::Box([-1.0, -1.0, 1.0, 1.0])));
        assert!(inside_shape(&e, &Shape::Polygon(vec![[-1.0, -1.0], [1.0, -1.0], [0.0, 1.5]])));
        assert!(inside_shape(&e, &Shape::Disc { center: [0.1, 0.0], radius: 0.7 }));
        assert!(!inside_shape(&e, &Shape::Disc { center: [0.1, 0.0], radius: 0.55 }));
    }
}
