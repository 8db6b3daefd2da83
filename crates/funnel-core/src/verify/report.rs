//! What a check returns: [`VerifyReport`], with the counts written into the generator's
//! certificate, and the first [`Escape`]. A file of its own: the report is what callers read,
//! and it changes apart from how the trials run.

use crate::generator::MonteCarloResult;

/// Where and how a run first left the funnel or the tracking box.
#[derive(Clone, Debug, PartialEq)]
pub struct Escape {
    /// Trial index.
    pub trial: u64,
    /// Time of the escape.
    pub t: f64,
    /// `V̂/β` at that time.
    pub level: f64,
    /// The error at that time.
    pub error: Vec<f64>,
    /// The reference state at that time.
    pub ref_state: Vec<f64>,
    /// True if it left the funnel, false if only the tracking box.
    pub left_funnel: bool,
}

/// The outcome of [`verify`].
///
/// [`verify`]: super::verify()
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyReport {
    /// The counts written into the generator's certificate.
    pub result: MonteCarloResult,
    /// Runs whose reference could not be extended inside the region for the whole duration
    /// (they are checked over the part that was generated).
    pub truncated_references: u64,
    /// Samples at which the feedback exceeded the input limits (clipping acted).
    pub clipped_samples: u64,
    /// The first escape, by trial index, if any.
    pub first_escape: Option<Escape>,
    /// Wall-clock time in seconds.
    pub seconds: f64,
}

impl VerifyReport {
    /// True if no run escaped.
    pub fn passed(&self) -> bool {
        self.result.funnel_escapes == 0 && self.result.tracking_escapes == 0
    }
}
