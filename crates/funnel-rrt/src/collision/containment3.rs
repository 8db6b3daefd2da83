//! The ellipsoid *inside* a shape: the workspace bounds and the goal region in 3D.
//!
//! Containment is conservative the other way round from contact: a test may answer "not
//! inside" for an ellipsoid that is inside by less than the rounding margin, never "inside" for
//! one that is not. Each test demands its inequality with the relative margin
//! [`CONTACT_SLACK`]; non-finite input answers `false`.

use super::{inside_disc, Ellipse, Ellipsoid, CONTACT_SLACK};
use crate::scene::Shape3;

/// True if the ellipsoid lies in the closed box `b = [xmin, ymin, zmin, xmax, ymax, zmax]`.
///
/// Exact: `E ⊆ B ⇔ AABB(E) ⊆ B`, because the AABB of an ellipsoid touches it on all six sides
/// (half-widths `√Σᵢᵢ`). Decided as `cᵢ − minᵢ ≥ (1 + CONTACT_SLACK) √Σᵢᵢ` and so on, with the
/// gap computed first so that its rounding is relative.
pub fn inside_box3(e: &Ellipsoid, b: &[f64; 6]) -> bool {
    if !b.iter().all(|x| x.is_finite()) {
        return false;
    }
    let c = e.center();
    let h = e.half_widths();
    (0..3).all(|i| {
        let reach = h[i] * (1.0 + CONTACT_SLACK);
        c[i] - b[i] >= reach && b[i + 3] - c[i] >= reach
    })
}

/// True if the ellipsoid lies in the closed ball with the given centre and radius.
///
/// Sound but *conservative*, not exact, as [`super::inside_disc`] in the plane: it decides
/// `|c − p| + a₀ ≤ r` (`a₀` the major semi-axis) with the relative margin, i.e.
/// `E ⊆ B(c, a₀) ⊆ B(p, r)`; the exact condition `max_{y ∈ E} |y − p| ≤ r` is smaller unless
/// `c − p` lies along the major axis (or vanishes). A non-finite centre or radius answers `false`.
pub fn inside_sphere(e: &Ellipsoid, center: [f64; 3], radius: f64) -> bool {
    if !(center.iter().all(|x| x.is_finite()) && radius.is_finite()) {
        return false;
    }
    let c = e.center();
    let d = [c[0] - center[0], c[1] - center[1], c[2] - center[2]];
    let a = e.semi_axes()[0];
    ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() + a) * (1.0 + CONTACT_SLACK) <= radius
}

/// True if the ellipsoid lies in the closed vertical cylinder with axis point `center`, radius
/// and height range `z`.
///
/// `E ⊆ D × [z₀, z₁]` exactly when the shadow of `E` on the `x`–`y` plane (the ellipse with the
/// leading 2×2 block of `Σ`) lies in the disc `D` and the height range `c₂ ± √Σ₂₂` of `E` in
/// `[z₀, z₁]`. The height test is exact (with the margin); the shadow's is
/// [`super::inside_disc`], sound and conservative. Non-finite input answers `false`.
pub fn inside_cylinder(e: &Ellipsoid, center: [f64; 2], radius: f64, z: [f64; 2]) -> bool {
    if !(z[0].is_finite() && z[1].is_finite()) {
        return false;
    }
    let c = e.center();
    let s = e.shape();
    let reach = e.half_widths()[2] * (1.0 + CONTACT_SLACK);
    if !(c[2] - z[0] >= reach && z[1] - c[2] >= reach) {
        return false;
    }
    // The leading block of a positive definite Σ is positive definite; a shadow that fails to
    // build (it cannot for a valid ellipsoid) answers `false`.
    Ellipse::new([c[0], c[1]], [[s[0][0], s[0][1]], [s[1][0], s[1][1]]])
        .is_some_and(|shadow| inside_disc(&shadow, center, radius))
}

/// True if the ellipsoid lies in the shape: [`inside_box3`], [`inside_sphere`] or
/// [`inside_cylinder`]. A convex hull is not a goal shape (scene validation refuses it: its
/// facets, which an exact test needs, are not part of the shape's data), so no ellipsoid is
/// reported inside one — the conservative answer.
pub fn inside_shape3(e: &Ellipsoid, s: &Shape3) -> bool {
    match s {
        Shape3::Box(b) => inside_box3(e, b),
        Shape3::Sphere { center, radius } => inside_sphere(e, *center, *radius),
        Shape3::Cylinder { center, radius, z } => inside_cylinder(e, *center, *radius, *z),
        Shape3::Convex(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::{ellipsoid, sphere_point};

    #[test]
    fn inside_the_box_up_to_touching_from_within() {
        let b = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];
        assert!(inside_box3(&ellipsoid([0.0; 3], [0.5, 0.2, 0.1], (0.4, 0.3, 0.2)), &b));
        let e = Ellipsoid::ball([0.0, 0.0, 0.5], 0.5 - 1e-7).unwrap();
        assert!(inside_box3(&e, &b));
        let e = Ellipsoid::ball([0.0, 0.0, 0.5], 0.5 + 1e-12).unwrap();
        assert!(!inside_box3(&e, &b));
        // A needle along the space diagonal reaches a corner although its centre is central.
        let s3 = 3.0f64.sqrt();
        let s2 = std::f64::consts::SQRT_2;
        let axes = [
            [1.0 / s3, 1.0 / s3, 1.0 / s3],
            [1.0 / s2, -1.0 / s2, 0.0],
            [1.0 / (s2 * s3), 1.0 / (s2 * s3), -2.0 / (s2 * s3)],
        ];
        let needle = |a: f64| Ellipsoid::from_axes([0.0; 3], [a, 1e-3, 1e-3], axes).unwrap();
        assert!(!inside_box3(&needle(1.74), &b));
        assert!(inside_box3(&needle(1.72), &b));
        assert!(!inside_box3(&e, &[-1.0, -1.0, -1.0, f64::INFINITY, 1.0, 1.0]));
    }

    #[test]
    fn inside_the_sphere_is_sound() {
        let e = ellipsoid([1.0, 0.0, 0.0], [1.0, 0.2, 0.1], (0.0, 0.0, 0.0));
        assert!(inside_sphere(&e, [0.0; 3], 2.0 + 1e-6), "along the major axis the bound is exact");
        assert!(!inside_sphere(&e, [0.0; 3], 2.0 - 1e-6));
        assert!(!inside_sphere(&e, [0.0; 3], f64::NAN));
        let e = ellipsoid([0.3, -0.2, 0.1], [1.0, 0.3, 0.2], (1.1, 0.4, -0.3));
        let r = 1.0 + (0.09f64 + 0.04 + 0.01).sqrt() + 1e-6;
        assert!(inside_sphere(&e, [0.0; 3], r));
        let l = e.cholesky();
        for k in 0..500 {
            let u = sphere_point(k, 500);
            let y = [0, 1, 2].map(|i| e.center()[i] + (0..3).map(|j| l[i][j] * u[j]).sum::<f64>());
            assert!((y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt() <= r);
        }
    }

    #[test]
    fn inside_the_cylinder_by_shadow_and_height() {
        let e = ellipsoid([0.0, 0.0, 1.0], [0.5, 0.3, 0.2], (0.3, 0.2, 0.1));
        let h = e.half_widths()[2];
        assert!(inside_cylinder(&e, [0.0, 0.0], 0.5 + 1e-6, [1.0 - h - 1e-7, 1.0 + h + 1e-7]));
        assert!(!inside_cylinder(&e, [0.0, 0.0], 0.5 + 1e-6, [1.0 - h + 1e-7, 3.0]), "pokes out of the bottom");
        assert!(!inside_cylinder(&e, [0.0, 0.0], 0.45, [-5.0, 5.0]), "pokes out of the side");
        assert!(!inside_cylinder(&e, [0.0, 0.0], 1.0, [f64::NAN, 5.0]));
        assert!(!inside_cylinder(&e, [f64::NAN, 0.0], 1.0, [-5.0, 5.0]));
    }

    #[test]
    fn inside_shape_dispatches() {
        let e = Ellipsoid::ball([0.0; 3], 0.5).unwrap();
        assert!(inside_shape3(&e, &Shape3::Box([-1.0, -1.0, -1.0, 1.0, 1.0, 1.0])));
        assert!(inside_shape3(&e, &Shape3::Sphere { center: [0.1, 0.0, 0.0], radius: 0.7 }));
        assert!(!inside_shape3(&e, &Shape3::Sphere { center: [0.1, 0.0, 0.0], radius: 0.55 }));
        assert!(inside_shape3(&e, &Shape3::Cylinder { center: [0.0, 0.1], radius: 0.7, z: [-1.0, 1.0] }));
        let big = Shape3::Convex(vec![[-9.0, -9.0, -9.0], [9.0, -9.0, -9.0], [0.0, 9.0, -9.0], [0.0, 0.0, 9.0]]);
        assert!(!inside_shape3(&e, &big), "a hull is never a goal");
    }
}
