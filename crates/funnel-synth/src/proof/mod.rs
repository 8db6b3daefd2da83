//! Proof-carrying generators: a generator file holds the certified points of the SOS programs
//! whose certificates synthesis accepted ([`funnel_core::Proof`]), and this module re-verifies
//! them without a solver, or finds them for a file that has none.
//!
//! * [`derive`](self): the programs re-derived from the file alone — its embedded spec gives
//!   the system, the error dynamics, the Taylor remainders and the formulation; its `V̂/β`,
//!   `K̂`, region and tracking box are the data; every other field it claims (variables,
//!   bounds, horizon, error map) is compared with what the spec gives.
//! * [`check_generator`]: `funnel check` — the seal, then every condition re-checked with the
//!   rigorous check (directed rounding, verified Cholesky) at the stored points, with `K̂` and
//!   `γ` taken from the file's fields, never from the stored values; the quadratic
//!   containment re-proved from `V̂`; every shell's certificate re-checked the same way. No
//!   stored flag or margin is trusted.
//! * [`prove_generator`]: `funnel prove` — the certificate SDPs solved again with `V̂`, `β`, `K̂`
//!   (and every shell's rate) fixed as the file has them, the points attached, checked as
//!   above, and the file sealed: for a file written before proofs were recorded, or a
//!   controller designed elsewhere.
//!
//! What a passing check proves, and what it assumes (the dynamics in the file are the robot's),
//! is written out in docs/THREAT_MODEL.md.

mod attach;
mod check;
mod derive;
mod failure;

pub use attach::prove_generator;
pub use check::{check_generator, CheckedCondition, ProofReport};
pub use failure::ProofFailure;
