//! The error type of funnel-core.

use thiserror::Error;

/// Everything that can go wrong in the modelling core. Every variant carries enough context to
/// tell the user what to change.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A polynomial was evaluated or compiled without a value for one of its variables.
    #[error("no value given for variable `{0}`")]
    MissingVariable(String),
    /// A variable name appears twice where names must be unique.
    #[error("variable `{0}` is listed twice")]
    DuplicateVariable(String),
    /// A polynomial's JSON is inconsistent (exponent vector length, negative or fractional
    /// exponent, non-finite coefficient).
    #[error("invalid polynomial: {0}")]
    InvalidPolynomial(String),
    /// A number that must be finite is NaN or infinite.
    #[error("{what} is not a finite number ({value})")]
    NotFinite {
        /// What the number is (e.g. "lower bound of `u`").
        what: String,
        /// The offending value.
        value: f64,
    },
    /// An interval or box is empty (`lo > hi`).
    #[error("empty interval for `{name}`: lower bound {lo} is above upper bound {hi}")]
    EmptyInterval {
        /// The variable whose interval is empty.
        name: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A dynamics expression could not be parsed.
    #[error("{context}: {message} at position {position} in `{text}`")]
    Parse {
        /// Where the expression comes from (e.g. "dynamics of `omega`").
        context: String,
        /// The full expression text.
        text: String,
        /// Byte offset of the problem in `text`.
        position: usize,
        /// What is wrong.
        message: String,
    },
    /// A system spec is malformed or contradictory.
    #[error("invalid spec: {0}")]
    Spec(String),
    /// A funnel generator file is malformed or of another format version.
    #[error("invalid funnel generator: {0}")]
    Generator(String),
    /// A domain needed by a Taylor model is missing or unsuitable.
    #[error("domain error: {0}")]
    Domain(String),
    /// Input/output failure, with the path.
    #[error("{path}: {message}")]
    Io {
        /// The file involved.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

/// Result alias for funnel-core.
pub type Result<T> = std::result::Result<T, CoreError>;

/// Checks that `value` is finite, naming it in the error otherwise.
pub fn ensure_finite(what: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::NotFinite { what: what.into(), value })
    }
}

/// Reads a text file, naming the path in the error.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| CoreError::Io { path: path.display().to_string(), message: e.to_string() })
}
