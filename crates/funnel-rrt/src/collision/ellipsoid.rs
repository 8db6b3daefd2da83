//! The funnel's cross-section in space: an ellipsoid as plain data.
//!
//! `E = { y ∈ ℝ³ : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }` with centre `c` and shape `Σ ≻ 0`. The narrow
//! phase works in the *whitened* frame `z = L⁻¹ (y − c)`, `Σ = L Lᵀ` (Cholesky, `L` lower
//! triangular), where `E` is the unit ball. The ellipsoid stores `L`, `L⁻¹` and the principal
//! axes (the eigen-decomposition of `Σ`), so that no query factorises or decomposes anything.

use nalgebra::Matrix3;

/// A closed ellipsoid `{ y : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }` in ℝ³.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    center: [f64; 3],
    shape: [[f64; 3]; 3],
    /// `L` of `Σ = L Lᵀ`, lower triangular (the entries above the diagonal are 0).
    chol: [[f64; 3]; 3],
    /// `L⁻¹`, lower triangular with a positive diagonal.
    whiten: [[f64; 3]; 3],
    /// The semi-axes `a₀ ≥ a₁ ≥ a₂ > 0`.
    semi_axes: [f64; 3],
    /// `axes[i]`: the unit direction of semi-axis `i` (an orthonormal frame).
    axes: [[f64; 3]; 3],
}

impl Ellipsoid {
    /// The ellipsoid with centre `c` and shape `Σ` (symmetrised: `(Σ + Σᵀ)/2`); `None` unless
    /// every number is finite and `Σ` is positive definite (its Cholesky factorisation and the
    /// inverse factor are finite with a positive diagonal).
    pub fn new(center: [f64; 3], shape: [[f64; 3]; 3]) -> Option<Self> {
        let mut s = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] = 0.5 * (shape[i][j] + shape[j][i]);
            }
        }
        if !(center.iter().all(|x| x.is_finite()) && s.iter().flatten().all(|x| x.is_finite())) {
            return None;
        }
        // Σ = L Lᵀ; every pivot must be positive (`!(r > 0)` also refuses a NaN).
        let positive = |r: f64| (r > 0.0 && r.is_finite()).then(|| r.sqrt());
        let l00 = positive(s[0][0])?;
        let (l10, l20) = (s[1][0] / l00, s[2][0] / l00);
        let l11 = positive(s[1][1] - l10 * l10)?;
        let l21 = (s[2][1] - l20 * l10) / l11;
        let l22 = positive(s[2][2] - l20 * l20 - l21 * l21)?;
        let chol = [[l00, 0.0, 0.0], [l10, l11, 0.0], [l20, l21, l22]];
        // W = L⁻¹ from W L = I, row by row.
        let (w00, w11, w22) = (1.0 / l00, 1.0 / l11, 1.0 / l22);
        let w10 = -w11 * l10 / l00;
        let w21 = -w22 * l21 / l11;
        let w20 = -(w21 * l10 + w22 * l20) / l00;
        let whiten = [[w00, 0.0, 0.0], [w10, w11, 0.0], [w20, w21, w22]];
        // A nearly singular Σ can overflow `L⁻¹`; every query relies on finite coefficients.
        if !whiten.iter().flatten().all(|w| w.is_finite()) {
            return None;
        }
        let (semi_axes, axes) = principal_frame(&s, l00 * l11 * l22)?;
        Some(Self { center, shape: s, chol, whiten, semi_axes, axes })
    }

    /// The ellipsoid with semi-axes `semi_axes[i] > 0` along the unit directions `axes[i]`:
    /// `Σ = Σᵢ aᵢ² uᵢ uᵢᵀ`. `None` unless the axes are orthonormal (to `1e-9`) and the result is
    /// a valid ellipsoid ([`Ellipsoid::new`]).
    pub fn from_axes(center: [f64; 3], semi_axes: [f64; 3], axes: [[f64; 3]; 3]) -> Option<Self> {
        // A zero semi-axis makes Σ singular, but rounding of the sum below may leave it barely
        // positive definite: refuse it here.
        if !semi_axes.iter().all(|a| *a > 0.0 && a.is_finite()) {
            return None;
        }
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                let off = (dot(axes[i], axes[j]) - want).abs();
                if off.is_nan() || off > 1e-9 {
                    return None;
                }
            }
        }
        let mut s = [[0.0; 3]; 3];
        for k in 0..3 {
            let a2 = semi_axes[k] * semi_axes[k];
            for i in 0..3 {
                for j in 0..3 {
                    s[i][j] += a2 * axes[k][i] * axes[k][j];
                }
            }
        }
        Self::new(center, s)
    }

    /// A ball of radius `r > 0` as an ellipsoid.
    pub fn ball(center: [f64; 3], r: f64) -> Option<Self> {
        let r2 = r * r;
        Self::new(center, [[r2, 0.0, 0.0], [0.0, r2, 0.0], [0.0, 0.0, r2]])
    }

    /// The same ellipsoid moved by `offset`; `None` if the new centre is not finite.
    pub fn translated(&self, offset: [f64; 3]) -> Option<Self> {
        let center = [self.center[0] + offset[0], self.center[1] + offset[1], self.center[2] + offset[2]];
        center.iter().all(|x| x.is_finite()).then_some(Self { center, ..*self })
    }

    /// The centre `c`.
    pub fn center(&self) -> [f64; 3] {
        self.center
    }

    /// The shape matrix `Σ` (symmetric; its eigenvalues are the squared semi-axes).
    pub fn shape(&self) -> [[f64; 3]; 3] {
        self.shape
    }

    /// The Cholesky factor `L` of `Σ = L Lᵀ` (lower triangular).
    pub fn cholesky(&self) -> [[f64; 3]; 3] {
        self.chol
    }

    /// The whitening matrix `L⁻¹` (lower triangular with a positive diagonal, so the map keeps
    /// orientation).
    pub fn whitening(&self) -> [[f64; 3]; 3] {
        self.whiten
    }

    /// The whitening map `z = L⁻¹ (y − c)`, under which the ellipsoid is the unit ball.
    #[inline]
    pub fn whiten(&self, y: [f64; 3]) -> [f64; 3] {
        let d = [y[0] - self.center[0], y[1] - self.center[1], y[2] - self.center[2]];
        let w = &self.whiten;
        [w[0][0] * d[0], w[1][0] * d[0] + w[1][1] * d[1], w[2][0] * d[0] + w[2][1] * d[1] + w[2][2] * d[2]]
    }

    /// `Lᵀ⁻¹ n = L⁻ᵀ n`: the direction in the original frame whose linear form `m·(y − c)` equals
    /// `n·z` on whitened points `z = L⁻¹ (y − c)`.
    #[inline]
    pub(crate) fn unwhiten_direction(&self, n: [f64; 3]) -> [f64; 3] {
        let w = &self.whiten;
        [w[0][0] * n[0] + w[1][0] * n[1] + w[2][0] * n[2], w[1][1] * n[1] + w[2][1] * n[2], w[2][2] * n[2]]
    }

    /// `(y − c)ᵀ Σ⁻¹ (y − c)`: ≤ 1 exactly on the ellipsoid.
    #[inline]
    pub fn level(&self, y: [f64; 3]) -> f64 {
        let z = self.whiten(y);
        dot(z, z)
    }

    /// The half-widths of the axis-aligned bounding box, `(√Σ₀₀, √Σ₁₁, √Σ₂₂)` (exact: the box
    /// touches the ellipsoid on every side, at `c ± Σ eᵢ / √Σᵢᵢ`).
    #[inline]
    pub fn half_widths(&self) -> [f64; 3] {
        [self.shape[0][0].sqrt(), self.shape[1][1].sqrt(), self.shape[2][2].sqrt()]
    }

    /// The axis-aligned bounding box `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    #[inline]
    pub fn aabb(&self) -> [f64; 6] {
        let h = self.half_widths();
        let c = self.center;
        [c[0] - h[0], c[1] - h[1], c[2] - h[2], c[0] + h[0], c[1] + h[1], c[2] + h[2]]
    }

    /// The semi-axes `[a₀, a₁, a₂]`, `a₀ ≥ a₁ ≥ a₂ > 0`: square roots of the eigenvalues of `Σ`.
    /// `a₀` is the largest distance from the centre to a point of `E`, `a₂` the smallest from
    /// the centre to the boundary.
    #[inline]
    pub fn semi_axes(&self) -> [f64; 3] {
        self.semi_axes
    }

    /// The principal frame: the semi-axes (as [`Ellipsoid::semi_axes`]) and `axes[i]`, the unit
    /// direction of semi-axis `i` (orthonormal to rounding).
    #[inline]
    pub fn principal_axes(&self) -> ([f64; 3], [[f64; 3]; 3]) {
        (self.semi_axes, self.axes)
    }

    /// The support function `h(n) = max_{y ∈ E} n·y = n·c + √(nᵀ Σ n)`.
    #[inline]
    pub fn support(&self, n: [f64; 3]) -> f64 {
        dot(n, self.center) + self.spread(n)
    }

    /// `√(nᵀ Σ n) = max_{y ∈ E} n·(y − c)`.
    #[inline]
    pub(crate) fn spread(&self, n: [f64; 3]) -> f64 {
        let s = &self.shape;
        let q = s[0][0] * n[0] * n[0]
            + s[1][1] * n[1] * n[1]
            + s[2][2] * n[2] * n[2]
            + 2.0 * (s[0][1] * n[0] * n[1] + s[0][2] * n[0] * n[2] + s[1][2] * n[1] * n[2]);
        q.max(0.0).sqrt()
    }

    /// An ellipsoid containing the Minkowski sum `E ⊕ B(δ)` of this ellipsoid and the ball of
    /// radius `δ ≥ 0`: `Σ' = (1 + 1/q) Σ + (1 + q) δ² I` with `q = g/δ`, `g = (a₀a₁a₂)^{1/3}`
    /// (the geometric mean of the semi-axes, `(det Σ)^{1/6}`, read off the Cholesky diagonal),
    /// as [`super::Ellipse::grown`] does in the plane.
    ///
    /// Sound for every `q > 0`: in a unit direction `n` with `s = √(nᵀΣn)`, the support of `Σ'`
    /// is `√((1 + 1/q)s² + (1 + q)δ²) ≥ s + δ`, the support of `E ⊕ B(δ)`, because
    /// `s²/q + qδ² − 2sδ = (s/√q − √q δ)² ≥ 0`; a convex set whose support is at least another's
    /// in every direction contains it. The choice of `q` makes it tight where `s = g`.
    ///
    /// Two simpler growths and why they are not used: adding `δ` to every semi-axis does *not*
    /// contain the sum — for a needle with semi-axes `(1, ε, ε)`, `ε → 0`, in the direction
    /// `n = (1, 1, 0)/√2` the grown support is `√((1 + δ)² + δ²)/√2 ≈ (1 + δ)/√2`, short of the
    /// sum's `1/√2 + δ`; scaling `E` about its centre by `1 + δ/a₂` does contain it
    /// (`B(δ) ⊆ (δ/a₂)(E − c)`), but along the major axis it adds `a₀ δ / a₂`, which for a thin
    /// ellipsoid is many times `δ`. `None` for a negative or non-finite `δ`.
    pub fn grown(&self, delta: f64) -> Option<Self> {
        if delta == 0.0 {
            return Some(*self);
        }
        if !(delta > 0.0 && delta.is_finite()) {
            return None;
        }
        let g = (self.chol[0][0] * self.chol[1][1] * self.chol[2][2]).cbrt();
        let q = g.max(f64::MIN_POSITIVE) / delta;
        let (f, h) = (1.0 + 1.0 / q, (1.0 + q) * delta * delta);
        let mut s = self.shape;
        for (i, row) in s.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = f * *x + if i == j { h } else { 0.0 };
            }
        }
        Self::new(self.center, s)
    }
}

/// `a·b`.
#[inline(always)]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The semi-axes (descending) and their unit directions from the eigen-decomposition of the
/// symmetric positive definite `s`; `l_diag_product = l₀₀ l₁₁ l₂₂ = √det Σ`.
///
/// The smallest eigenvalue is taken as `det Σ / (λ₀ λ₁)` (capped at `λ₁`) rather than as the
/// decomposition's, whose absolute error `≈ ε λ₀` would be all of it for a very thin ellipsoid;
/// the Cholesky diagonal gives `det Σ` to a few ulps relative.
fn principal_frame(s: &[[f64; 3]; 3], l_diag_product: f64) -> Option<([f64; 3], [[f64; 3]; 3])> {
    let m = Matrix3::new(s[0][0], s[0][1], s[0][2], s[1][0], s[1][1], s[1][2], s[2][0], s[2][1], s[2][2]);
    let eigen = m.try_symmetric_eigen(f64::EPSILON, 10_000)?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    let lambda = order.map(|i| eigen.eigenvalues[i]);
    let axes = order.map(|i| {
        let v = eigen.eigenvectors.column(i);
        [v[0], v[1], v[2]]
    });
    let det = l_diag_product * l_diag_product;
    let smallest = (det / (lambda[0] * lambda[1])).min(lambda[1]);
    let semi_axes = [lambda[0].sqrt(), lambda[1].sqrt(), smallest.sqrt()];
    let valid = semi_axes.iter().all(|a| *a > 0.0 && a.is_finite()) && axes.iter().flatten().all(|x| x.is_finite());
    valid.then_some((semi_axes, axes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::rotation;

    #[test]
    fn an_ellipsoid_from_its_axes_has_those_axes() {
        for (a, angles) in [
            ([2.0, 0.5, 0.1], (0.3, -0.7, 1.1)),
            ([1.0, 1.0, 1.0], (0.0, 0.0, 0.0)),
            ([3.0, 3.0, 1e-2], (2.0, 0.4, -0.2)),
        ] {
            let axes = rotation(angles.0, angles.1, angles.2);
            let e = Ellipsoid::from_axes([1.0, -2.0, 0.5], a, axes).unwrap();
            let got = e.semi_axes();
            for k in 0..3 {
                assert!((got[k] - a[k]).abs() < 1e-12 * a[0], "{got:?} vs {a:?}");
                // The vertex at distance a_k along axis k lies on the boundary (level 1).
                let p = [1.0 + a[k] * axes[k][0], -2.0 + a[k] * axes[k][1], 0.5 + a[k] * axes[k][2]];
                assert!((e.level(p) - 1.0).abs() < 1e-11, "{}", e.level(p));
            }
            let (_, frame) = e.principal_axes();
            for i in 0..3 {
                for j in 0..3 {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot(frame[i], frame[j]) - want).abs() < 1e-12);
                }
            }
        }
        let skew = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Ellipsoid::from_axes([0.0; 3], [1.0; 3], skew).is_none(), "axes not orthonormal");
        assert!(Ellipsoid::from_axes([0.0; 3], [1.0, 0.0, 1.0], rotation(0.1, 0.2, 0.3)).is_none());
    }

    #[test]
    fn whitening_maps_the_ellipsoid_to_the_unit_ball() {
        let s = [[4.0, 1.0, 0.5], [1.0, 2.0, -0.3], [0.5, -0.3, 1.0]];
        let e = Ellipsoid::new([1.0, -2.0, 3.0], s).unwrap();
        let l = e.cholesky();
        let w = e.whitening();
        // L Lᵀ = Σ and W L = I.
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l[i][k] * l[j][k]).sum();
                assert!((llt - s[i][j]).abs() < 1e-14);
                let wl: f64 = (0..3).map(|k| w[i][k] * l[k][j]).sum();
                assert!((wl - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        // Boundary points c + L u (|u| = 1) have level 1 and lie under the support plane.
        for k in 0..50 {
            let (t, p) = (k as f64 * 0.7, k as f64 * 0.31);
            let u = [t.cos() * p.sin(), t.sin() * p.sin(), p.cos()];
            let y = [0, 1, 2].map(|i| e.center()[i] + (0..3).map(|j| l[i][j] * u[j]).sum::<f64>());
            assert!((e.level(y) - 1.0).abs() < 1e-13);
            assert!(e.support(u) >= dot(u, y) - 1e-12);
        }
        // tr Σ = Σ aᵢ², det Σ = Π aᵢ².
        let a = e.semi_axes();
        assert!((a.iter().map(|x| x * x).sum::<f64>() - 7.0).abs() < 1e-12);
        let det = 4.0 * (2.0 - 0.09) - 1.0 * (1.0 + 0.15) + 0.5 * (-0.3 - 1.0);
        assert!((a.iter().map(|x| x * x).product::<f64>() - det).abs() < 1e-12);
        assert!(a[0] >= a[1] && a[1] >= a[2]);
    }

    #[test]
    fn invalid_shapes_are_refused() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Ellipsoid::new([f64::NAN, 0.0, 0.0], id).is_none());
        assert!(Ellipsoid::new([0.0, 0.0, f64::INFINITY], id).is_none());
        assert!(Ellipsoid::new([0.0; 3], [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_none(), "indefinite");
        assert!(Ellipsoid::new([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]).is_none(), "singular");
        assert!(Ellipsoid::new([0.0; 3], [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]]).is_none());
        // Extremely ill-conditioned shapes: refused, or with a finite whitening map.
        for tiny in [1e-300, 5e-324, 1e-160] {
            let s = [[tiny, 1e-160, 0.0], [1e-160, 1e-19, 0.0], [0.0, 0.0, 1.0]];
            if let Some(e) = Ellipsoid::new([0.0; 3], s) {
                assert!(e.whitening().iter().flatten().all(|w| w.is_finite()));
                assert!(e.semi_axes().iter().all(|a| a.is_finite() && *a > 0.0));
            }
        }
        assert!(Ellipsoid::ball([0.0; 3], 0.0).is_none());
        // An asymmetric Σ is symmetrised.
        let e = Ellipsoid::new([0.0; 3], [[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        assert_eq!(e.shape()[0][1], 0.5);
        assert_eq!(e.shape()[1][0], 0.5);
    }

    #[test]
    fn a_thin_ellipsoid_keeps_its_smallest_semi_axis() {
        // Semi-axes 1e2 : 1 : 1e-2 (κ(Σ) = 1e8), rotated. Σ itself, summed from the axes, holds
        // its smallest eigenvalue only to about ε κ ≈ 2e-8 relative; the semi-axis keeps that.
        let a = [1e2, 1.0, 1e-2];
        let e = Ellipsoid::from_axes([0.0; 3], a, rotation(0.4, 1.0, -0.6)).unwrap();
        let got = e.semi_axes();
        assert!((got[2] / a[2] - 1.0).abs() < 1e-7, "{got:?}");
        assert!((got[0] / a[0] - 1.0).abs() < 1e-12, "{got:?}");
    }

    #[test]
    fn aabb_touches_the_ellipsoid() {
        let e = Ellipsoid::from_axes([0.5, 1.0, -1.0], [2.0, 1.0, 0.25], rotation(0.7, 0.2, 1.3)).unwrap();
        let b = e.aabb();
        for i in 0..3 {
            let mut n = [0.0; 3];
            n[i] = 1.0;
            assert!((e.support(n) - b[i + 3]).abs() < 1e-14);
            n[i] = -1.0;
            assert!((-e.support(n) - b[i]).abs() < 1e-14);
        }
        let moved = e.translated([1.0, 2.0, 3.0]).unwrap();
        assert_eq!(moved.center(), [1.5, 3.0, 2.0]);
        assert_eq!(moved.shape(), e.shape());
        assert!(e.translated([f64::NAN, 0.0, 0.0]).is_none());
    }

    #[test]
    fn grown_contains_the_minkowski_sum_of_a_thin_ellipsoid() {
        for a in [[1.0, 1e-2, 1e-2], [1.0, 1.0, 1e-3], [0.3, 0.2, 0.1]] {
            let e = Ellipsoid::from_axes([0.0; 3], a, rotation(0.3, 0.5, 0.9)).unwrap();
            let delta = 0.05;
            let g = e.grown(delta).unwrap();
            for k in 0..2000 {
                let (t, p) = (k as f64 * 2.399963, ((k as f64 + 0.5) / 2000.0 * 2.0 - 1.0).acos());
                let n = [t.cos() * p.sin(), t.sin() * p.sin(), p.cos()];
                let want = e.support(n) + delta;
                assert!(g.support(n) >= want - 1e-12, "{a:?} direction {n:?}: {} < {want}", g.support(n));
            }
        }
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert_eq!(e.grown(0.0), Some(e));
        assert!(e.grown(-1.0).is_none() && e.grown(f64::NAN).is_none() && e.grown(f64::INFINITY).is_none());
        // Adding δ to each semi-axis would not do: the needle's counter-example.
        let needle = Ellipsoid::from_axes([0.0; 3], [1.0, 1e-6, 1e-6], rotation(0.0, 0.0, 0.0)).unwrap();
        let added = Ellipsoid::from_axes([0.0; 3], [1.1, 0.1 + 1e-6, 0.1 + 1e-6], rotation(0.0, 0.0, 0.0)).unwrap();
        let n = [std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2, 0.0];
        assert!(added.support(n) < needle.support(n) + 0.1 - 1e-3);
        assert!(needle.grown(0.1).unwrap().support(n) >= needle.support(n) + 0.1);
    }
}
