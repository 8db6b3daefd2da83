//! Which of the tuning keys a `[synthesis]` table left out ([`UnsetKeys`]), for the defaults
//! chosen from the system.

/// Which of the tuning keys a `[synthesis]` table left out (see [`crate::defaults`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UnsetKeys {
    /// `degree_k` absent.
    pub degree_k: bool,
    /// `taylor_degree` absent.
    pub taylor_degree: bool,
    /// `degree_input_multiplier` absent.
    pub degree_input_multiplier: bool,
    /// `degree_lambda` absent.
    pub degree_lambda: bool,
    /// `degree_multiplier` absent.
    pub degree_multiplier: bool,
    /// `lump_scale` absent.
    pub lump_scale: bool,
}
