//! The error type of synthesis: what the user wrote wrong (the spec, the arguments of a call)
//! apart from what went wrong below (the SOS layer, the modelling core).

use funnel_core::CoreError;
use funnel_sos::SosError;
use thiserror::Error;

/// Everything that can go wrong in a synthesis or a shell certificate.
#[derive(Debug, Clone, Error)]
pub enum SynthError {
    /// The `[synthesis]` table, or the part of the system spec it reads, is wrong or names
    /// something the formulation cannot take; the message names the key (`[synthesis].…`,
    /// `[system.bounds].…`) and what to change.
    #[error("{0}")]
    Spec(String),
    /// The SDPs would be larger than the spec's limits (`max_gram_order`, `max_sdp_columns`,
    /// `max_sdp_memory_mb`):
    /// refused before anything is built; the message says which limit, by how much, and which
    /// keys lower it.
    #[error("{0}")]
    TooLarge(String),
    /// An argument of a call is wrong: a shell's level or box, a generator of another system.
    #[error("{0}")]
    Argument(String),
    /// Cancelled (its [`funnel_core::CancelFlag`] was raised, e.g. by Ctrl-C): nothing was
    /// written.
    #[error("interrupted")]
    Interrupted,
    /// The SOS layer failed where no outcome of the method can take its place (a program this
    /// crate built that the SOS layer refuses is a bug here, reported as it is).
    #[error(transparent)]
    Sos(SosError),
    /// The modelling core (a polynomial, a region, the error dynamics).
    #[error(transparent)]
    Core(#[from] CoreError),
}

impl From<SosError> for SynthError {
    /// A cancelled solve is a cancelled synthesis; anything else stays the SOS layer's error.
    fn from(e: SosError) -> Self {
        match e {
            SosError::Interrupted => SynthError::Interrupted,
            other => SynthError::Sos(other),
        }
    }
}

impl SynthError {
    /// The solve information of a solver outcome that is not a solution (infeasible, numerical
    /// trouble, a limit): the synthesis takes such an SDP as a failed attempt, not an error.
    pub fn info(&self) -> Option<&funnel_sos::SolveInfo> {
        match self {
            SynthError::Sos(e) => e.info(),
            _ => None,
        }
    }
}

/// Result alias for synthesis.
pub type Result<T> = std::result::Result<T, SynthError>;
