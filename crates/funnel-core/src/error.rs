//! The error type of funnel-core.

use thiserror::Error;

/// Everything that can go wrong in the modelling core. Every variant carries enough context to
/// tell the user what to change.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// The work was cancelled (a [`crate::CancelFlag`] was raised, e.g. by Ctrl-C).
    #[error("interrupted")]
    Interrupted,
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
    /// A dynamics expression could not be parsed (including one nested deeper than
    /// [`crate::expr::MAX_EXPR_DEPTH`] or longer than [`crate::expr::MAX_EXPR_LEN`]). The message
    /// quotes `text` in full up to [`QUOTE_LIMIT`] bytes, else an excerpt around `position`.
    #[error("{context}: {message} at position {position} in {}", quote_around(text, *position))]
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
    /// A certified field of a generator file differs from what was certified: its digest does
    /// not match the one recorded when the file was sealed (the file was edited by hand, or a
    /// field was deleted).
    #[error(
        "generator field `{field}` differs from what was certified (its digest does not match the \
         recorded one): the file was changed after it was certified; re-run the command that made \
         it, or `funnel prove` to certify the file as it is now"
    )]
    Tampered {
        /// The field, as the file names it (`beta`, `K`, `certificate.shells`).
        field: String,
    },
    /// A polynomial (a product, a power, a parsed expression, a file's monomial, a Taylor order)
    /// would have a total degree above [`crate::polynomial::MAX_DEGREE`].
    #[error("{what} has degree {degree}, above the limit MAX_DEGREE = {limit}")]
    DegreeLimit {
        /// What would have that degree, naming the user's input.
        what: String,
        /// The degree it would have (`u64`: it may not fit the `u32` exponents).
        degree: u64,
        /// The limit, [`crate::polynomial::MAX_DEGREE`].
        limit: u32,
    },
    /// A polynomial product would form more term pairs than
    /// [`crate::polynomial::MAX_PRODUCT_TERMS`] (a time and memory bound, e.g. `(a + b + … + 1)^64`).
    #[error(
        "{what} multiplies a polynomial of {left} terms by one of {right} terms, above the limit \
         MAX_PRODUCT_TERMS = {limit} term pairs"
    )]
    ProductLimit {
        /// What is being multiplied, naming the user's input.
        what: String,
        /// Terms of the left factor.
        left: usize,
        /// Terms of the right factor.
        right: usize,
        /// The limit, [`crate::polynomial::MAX_PRODUCT_TERMS`].
        limit: usize,
    },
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

/// Longest expression text a [`CoreError::Parse`] message quotes in full; longer texts are
/// quoted as an excerpt of about this many bytes around the error position, so that an error
/// about a 100 000-character input stays readable.
pub const QUOTE_LIMIT: usize = 200;

/// `text` in backticks if it is at most [`QUOTE_LIMIT`] bytes, else the excerpt of about that
/// length around byte `position` (cut at character boundaries, `…` marking the cuts) and the
/// full length.
fn quote_around(text: &str, position: usize) -> String {
    if text.len() <= QUOTE_LIMIT {
        return format!("`{text}`");
    }
    let half = QUOTE_LIMIT / 2;
    let mut lo = position.min(text.len()).saturating_sub(half);
    while !text.is_char_boundary(lo) {
        lo -= 1;
    }
    let mut hi = (lo + QUOTE_LIMIT).min(text.len());
    while !text.is_char_boundary(hi) {
        hi += 1;
    }
    let pre = if lo > 0 { "…" } else { "" };
    let post = if hi < text.len() { "…" } else { "" };
    format!("`{pre}{}{post}` ({} bytes in all)", &text[lo..hi], text.len())
}

/// Result alias for funnel-core.
pub type Result<T> = std::result::Result<T, CoreError>;

/// Checks that `value` is finite, naming it in the error otherwise.
pub(crate) fn ensure_finite(what: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::NotFinite { what: what.into(), value })
    }
}

/// Reads a text file, naming the path in the error.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| CoreError::Io { path: path.display().to_string(), message: e.to_string() })
}
