//! Why a generator's proof does not check ([`ProofFailure`]).

use std::fmt;

/// The first obligation a generator file fails, named so that a user can tell what is wrong
/// with the file (an edited field, a proof of another program, a condition that does not hold).
#[derive(Clone, Debug, PartialEq)]
pub enum ProofFailure {
    /// The file carries no proof (written before proofs were recorded, or it was removed).
    NoProof,
    /// The file was never sealed: its fields are bound to nothing.
    Unsealed,
    /// A certified field differs from the digest recorded when the file was sealed.
    Tampered {
        /// The field, as the file names it.
        field: String,
    },
    /// A field claims what the file's own spec contradicts.
    Metadata {
        /// The field.
        field: &'static str,
        /// What the file says.
        file: String,
        /// What the spec gives.
        derived: String,
    },
    /// The region reaches outside what the formulation's remainders were bounded over.
    Region {
        /// The reference variable.
        variable: String,
        /// What is wrong.
        problem: String,
    },
    /// `V̂` or `K̂` has a term the certified form cannot have.
    Form {
        /// `V` or `K`.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The stored point belongs to a program of another layout (another version's formulation,
    /// or edited tuning keys).
    Layout {
        /// Which program (`decrease`, `containment`, `shell 0`).
        program: String,
    },
    /// A condition does not hold at the stored point with the file's data.
    Condition {
        /// Which program.
        program: String,
        /// The constraint (a Gram block, a multiplier, an equality).
        constraint: String,
        /// Its margin (negative or NaN).
        margin: f64,
        /// Why it failed.
        cause: String,
    },
    /// `γ` is missing or not negative: `V̂` is not shown to decrease.
    Gamma {
        /// The file's `certificate.gamma`.
        gamma: Option<f64>,
    },
    /// The quadratic `V̂`'s tracking containment or positivity is not proved.
    Containment,
    /// The Monte Carlo check recorded in the file saw escapes.
    MonteCarlo {
        /// Runs that left the funnel.
        funnel_escapes: u64,
        /// Runs that left the tracking box.
        tracking_escapes: u64,
    },
    /// The proof holds but the file's own record does not claim a certificate (a flag flipped
    /// to `false`, `"check": "floating-point"`, a margin that is not positive): a file passes
    /// only when what it says and what it proves agree.
    Record(String),
    /// The programs could not be re-derived from the file (an unreadable spec, a size refusal).
    Derive(String),
}

impl fmt::Display for ProofFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProofFailure::NoProof => write!(
                f,
                "the file carries no proof (`certificate.proof`): it cannot be re-checked; `funnel prove` attaches one"
            ),
            ProofFailure::Unsealed => write!(
                f,
                "the file was never sealed (`certificate.digests` is empty): its fields are bound to no certificate; `funnel prove` certifies and seals it"
            ),
            ProofFailure::Tampered { field } => write!(
                f,
                "field `{field}` differs from what was certified (its digest does not match): the file was changed after it was certified"
            ),
            ProofFailure::Metadata { field, file, derived } => {
                write!(f, "field `{field}` says {file}, but the file's own spec gives {derived}")
            }
            ProofFailure::Region { variable, problem } => write!(f, "field `region`, bound of `{variable}`: {problem}"),
            ProofFailure::Form { field, problem } => write!(f, "field `{field}`: {problem}"),
            ProofFailure::Layout { program } => write!(
                f,
                "the stored point of the {program} program does not fit the program derived from the file \
                 (another version's formulation, or edited [synthesis] keys)"
            ),
            ProofFailure::Condition { program, constraint, margin, cause } => write!(
                f,
                "the {program} condition does not hold for the file's V̂/β and K̂: `{constraint}` fails (margin {margin:.3e}): {cause}"
            ),
            ProofFailure::Gamma { gamma } => match gamma {
                Some(g) => write!(f, "field `certificate.gamma` is {g}: V̂ is not shown to decrease (γ must be negative)"),
                None => write!(f, "field `certificate.gamma` is missing: V̂ is not shown to decrease"),
            },
            ProofFailure::Containment => write!(
                f,
                "the tracking containment {{V̂ ≤ β}} ⊂ E or V̂ ≻ 0 is not proved for the file's V̂/β over its region"
            ),
            ProofFailure::MonteCarlo { funnel_escapes, tracking_escapes } => write!(
                f,
                "field `certificate.monte_carlo` records {funnel_escapes} funnel and {tracking_escapes} tracking escapes"
            ),
            ProofFailure::Record(m) => write!(f, "the file's certificate record does not claim a certificate: {m}"),
            ProofFailure::Derive(m) => write!(f, "the programs cannot be re-derived from the file: {m}"),
        }
    }
}

impl std::error::Error for ProofFailure {}
