//! The SOS formulation of the funnel-generator conditions for a region scale `p` (the decrease
//! of `V̂` on its level set, the input limits, the tracking box; docs/GUIDE.md §3).
//!
//! With `V̂ = eᵀPe`, `β = 1`, `K̂` the total input, box constraints `g_k ≥ 0` on every bounded
//! non-error variable that occurs (region variables scaled by `p`, Taylor remainders `w_i`
//! and disturbances normalised to `[−1, 1]`):
//!
//! ```text
//! main     γ − ∇_e V̂·F(e, r, K̂, d, w) − λ(V̂ − 1) − Σ_k μ_k g_k        SOS, λ free, μ_k SOS
//! input j  hi_j + ρ_j γ − K̂_j − σ⁺_j (1 − V̂) − Σ_k ν⁺_jk g_k          SOS, σ⁺, ν⁺ SOS
//!          K̂_j − lo_j + ρ_j γ − σ⁻_j (1 − V̂) − Σ_k ν⁻_jk g_k          SOS
//! ```
//!
//! (`ρ_j` the half-width of input `j`): one `γ` measures the violation of the decrease
//! condition and of the input limits, so every program is feasible and `γ < 0` certifies
//! both. The tracking requirement `{V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}` is the LMI `P − E_ii/c_i² ⪰ 0`,
//! an SOS constraint on the quadratic form `V̂ − e_i²/c_i²` with the linear basis; the
//! conditioning cap is `νI ⪯ P ⪯ κνI`.
//!
//! **A quartic `V̂`** (`degree_v = 4`: terms of degree 2 to 4 in `e`, no horizon, no `x_r`):
//! `{V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}` becomes `V̂ − e_i²/c_i²` SOS over the monomials of degree 1 and 2
//! (sufficient: then `V̂ ≥ e_i²/c_i²` everywhere); the cap becomes `V̂ − ν|e|²` SOS and
//! `κν|e|² − eᵀPe` SOS on the quadratic part `eᵀPe`; and the quartic part is held above
//! `ν·μ|e|⁴` ([`QUARTIC_FLOOR`]) so that the input-limit conditions, whose leading part is
//! `σ·(quartic part)`, can have strictly positive definite Grams.
//!
//! Two programs are compiled once per synthesis and re-solved with new parameter values:
//! the **K̂ step** ([`KStep`]: `V̂` a parameter polynomial; searches `K̂`, `λ`, the
//! multipliers) and the **V̂ step** ([`VStep`]: `K̂`, `λ`, `σ±` parameter polynomials;
//! searches `V̂`, the box multipliers). Region bounds are parameters in both.
//!
//! Variables that occur in no dynamics equation (for the pendulum `ω_r`) are left out of
//! every polynomial and multiplier.
//!
//! **Time-varying generators** (a horizon `T`): only `V̂ = eᵀ(P₀ + tP₁)e` depends on `t`, and
//! `∂V̂/∂t = eᵀP₁e` joins `V̂̇`. `K̂`, `λ` and every multiplier are independent of `t`, and an
//! affine time-varying region bound enters as `(z − lo(t))(H − z) ≥ 0`, `(z − L)(hi(t) − z) ≥ 0`
//! ([`RegionParams`]). Every condition is then affine in `t`, so it holds for all
//! `t ∈ [0, T]` iff it holds at `t = 0` and `t = T`: each condition becomes two SOS
//! constraints without `t` (exact, and no Gram basis contains `t`).

mod boxes;
mod formulation;
mod inputs;
mod kstep;
mod objective;
mod region;
mod vstep;

pub use super::lumping::LumpedBall;
pub use super::symmetry::{SignFlip, Symmetry};
pub(crate) use boxes::OnBoxes;
pub(crate) use formulation::TIME;
pub use formulation::{Formulation, QUARTIC_FLOOR};
pub use kstep::{KStep, KStepResult};
pub(crate) use objective::{Objective, MARGIN_CAP};
pub use region::RegionParams;
pub use vstep::VStep;
