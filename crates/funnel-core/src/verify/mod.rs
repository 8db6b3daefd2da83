//! The Monte Carlo check of a funnel generator, independent of the SOS proof.
//!
//! Each trial simulates the **true** system — exact `sin`/`cos`, inputs clipped to `U` — in
//! closed loop with `u = K̂(t, e, x_r, u_r)`, tracking an admissible reference, and counts an
//! escape when the state leaves the funnel (`V̂(t, e, x_r) > β(1 + level_tol)`) or the error
//! leaves the tracking box `E`. Trials start *on* the funnel boundary, where the decrease
//! condition `dV̂/dt < 0` is tight, so a wrong `V̂` or `K̂` shows quickly.
//!
//! * **References** are piecewise constant in the reference inputs, chosen by rejection so that
//!   the reference stays in `R^s(t)`: a candidate segment (a random point of the input box, or a
//!   bang-bang corner) is accepted if the reference stays inside over the segment and some
//!   constant continuation keeps it inside for a look-ahead window afterwards (a witness that
//!   the end state is viable — a double integrator at full speed near its bound cannot stop in
//!   time). Time-varying input bounds are respected over the whole segment (the input is drawn
//!   from the intersection of the bounds over the segment). Unrestricted reference states
//!   start uniformly in `[−π, π]`.
//! * **Disturbances**, per trial: a constant vertex of `D` (worst case), bang-bang switching
//!   between vertices at random times, or random piecewise-constant values in `D`.
//! * Trials are independent and deterministic given `(seed, trial index)`, whatever the number
//!   of threads.
//!
//! **Bounded work.** [`VerifyOptions::check`] refuses, before anything runs: no trials; a run
//! shorter than one step `dt` or not finite; a run of more than [`MAX_RUN_STEPS`] steps (each
//! run keeps its trajectory, `8·(1 + 2n + m + m_r + n_d)` bytes per step); and a check of more
//! than [`MAX_TOTAL_STEPS`] RK4 steps in all (`trials × ⌈duration/dt⌉`).

mod options;
mod report;
mod run;
mod sample;
mod trial;

pub use options::{VerifyOptions, MAX_RUN_STEPS, MAX_TOTAL_STEPS};
pub use report::{Escape, VerifyReport};
pub use run::{verify, verify_and_record};
pub use sample::{boundary_point, gaussian, DisturbanceSchedule};

#[cfg(test)]
mod tests;
