//! The seal of a generator file: a digest of every certified field, recorded by the command
//! that certified the file ([`FunnelGenerator::seal`]) and compared with the fields whenever a
//! file is read ([`FunnelGenerator::check_seal`]), so that an edit — `β` halved, `K̂` scaled,
//! a shell's rate raised, a flag flipped, a field deleted — is refused with the field named.
//!
//! Every field is certified except the generator's `name` (a label), fields this version does
//! not know (kept as they were, never read) and the digests themselves. A known field that a
//! file lacks is digested as `null`, so deleting one is an edit like any other.
//!
//! The seal is integrity, not authenticity (anyone can recompute a digest): it names what was
//! changed. What proves a file is re-checking its proof, which trusts no digest
//! (funnel-synth's `proof` module, `funnel check`).

use super::FunnelGenerator;
use crate::digest::digest_value;
use crate::error::{CoreError, Result};
use serde_json::Value;
use std::collections::BTreeMap;

/// The certified top-level fields, as the file names them.
const FIELDS: &[&str] = &[
    "format",
    "system",
    "error",
    "state_vars",
    "input_vars",
    "ref_state_vars",
    "ref_input_vars",
    "error_vars",
    "disturbance_vars",
    "time_varying",
    "horizon",
    "V",
    "beta",
    "K",
    "region",
    "input_bounds",
    "disturbance_bounds",
    "tracking_bounds",
];

/// The certified fields of `certificate` (every one but the digests).
const CERTIFICATE_FIELDS: &[&str] =
    &["solver", "statuses", "gamma", "sos_check_passed", "sos_margins", "check", "monte_carlo", "shells", "proof"];

impl FunnelGenerator {
    /// The digest of every certified field, by name (`beta`, `certificate.shells`).
    fn field_digests(&self) -> BTreeMap<String, String> {
        let json = serde_json::to_value(self).unwrap_or(Value::Null);
        let null = Value::Null;
        let cert = json.get("certificate").unwrap_or(&null);
        let mut out = BTreeMap::new();
        for f in FIELDS {
            out.insert((*f).to_string(), digest_value(json.get(*f).unwrap_or(&null)));
        }
        for f in CERTIFICATE_FIELDS {
            out.insert(format!("certificate.{f}"), digest_value(cert.get(*f).unwrap_or(&null)));
        }
        out
    }

    /// Records the digest of every certified field in [`Certificate::digests`]: what a command
    /// that certified the generator (synthesis, `funnel prove`, `funnel verify`, `funnel
    /// dwell`) does last, before the file is written.
    ///
    /// [`Certificate::digests`]: super::Certificate::digests
    pub fn seal(&mut self) {
        self.certificate.digests.clear();
        self.certificate.digests = self.field_digests();
    }

    /// Adds a certified shell ([`super::Certificate::add_shell`]); a sealed generator is sealed
    /// again over it, after its seal is found to hold (an edited generator gets no fresh seal
    /// over its edit).
    pub fn add_shell(&mut self, shell: super::ShellRate) -> Result<()> {
        let sealed = self.is_sealed();
        if sealed {
            self.check_seal()?;
        }
        self.certificate.add_shell(shell);
        if sealed {
            self.seal();
        }
        Ok(())
    }

    /// Whether the generator was sealed.
    pub fn is_sealed(&self) -> bool {
        !self.certificate.digests.is_empty()
    }

    /// Compares every certified field with its recorded digest: `Ok` for a file never sealed
    /// (it is then not certified, [`super::Certificate::is_certified`]) or one whose fields
    /// are all as sealed; [`CoreError::Tampered`] naming the first field that differs, or
    /// whose digest is missing.
    pub fn check_seal(&self) -> Result<()> {
        if !self.is_sealed() {
            return Ok(());
        }
        for (field, digest) in self.field_digests() {
            if self.certificate.digests.get(&field) != Some(&digest) {
                return Err(CoreError::Tampered { field });
            }
        }
        Ok(())
    }
}
