//! What several unit-test modules of the crate share: the domains of the paper's systems.

use crate::interval::NamedBox;

/// The vehicle's error and reference domain the tests use: errors within ±0.3, speed
/// `v_r ∈ [0.5, 2.5]`, inputs `u_r1 ∈ [−1, 1]`, `u_r2 ∈ [−0.6, 0.6]` (the paper's region).
pub(crate) fn bicycle_domain() -> NamedBox {
    NamedBox::of(&[
        ("e_along", -0.3, 0.3),
        ("e_cross", -0.3, 0.3),
        ("e_theta", -0.3, 0.3),
        ("e_v", -0.3, 0.3),
        ("v_r", 0.5, 2.5),
        ("u_r1", -1.0, 1.0),
        ("u_r2", -0.6, 0.6),
    ])
    .unwrap()
}
