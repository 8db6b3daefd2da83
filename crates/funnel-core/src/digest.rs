//! SHA-256 digests of JSON values in a canonical form: what binds a generator file's certified
//! fields to the proof it carries ([`crate::generator`]'s seal), and what fingerprints the layout
//! of an SOS program (funnel-sos).
//!
//! **Canonical form.** Object keys sorted, no whitespace, numbers as `serde_json` writes them
//! (the shortest decimal that reads back to the same `f64`, so a value that survives a
//! read-write cycle keeps its digest), strings JSON-escaped. Two values have the same canonical
//! form exactly when they are equal as JSON data.
//!
//! A digest is integrity, not authenticity: anyone can recompute one. It catches an edit made
//! without the tools (and names the field); what makes a file trustworthy is re-checking its
//! proof (`funnel check`), which trusts no digest and no stored flag.

use serde_json::Value;
use sha2::{Digest, Sha256};
use std::fmt::Write;

/// The prefix of every digest this crate writes: the algorithm, so that a future one can be
/// told apart.
pub const DIGEST_PREFIX: &str = "sha256:";

/// `sha256:` followed by the lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let hash = Sha256::digest(bytes);
    let mut out = String::with_capacity(DIGEST_PREFIX.len() + 64);
    out.push_str(DIGEST_PREFIX);
    for b in hash {
        let _ = write!(out, "{b:02x}");
    }
    out
}

/// The canonical text of a JSON value (see the module doc).
pub fn canonical(value: &Value) -> String {
    let mut out = String::new();
    write_canonical(value, &mut out);
    out
}

fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_canonical(&map[k], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(v, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// The digest of a JSON value's canonical form.
pub fn digest_value(value: &Value) -> String {
    sha256_hex(canonical(value).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_order_and_layout_do_not_change_a_digest_but_a_value_does() {
        let a: Value = serde_json::from_str(r#"{"b": [1.5, 2], "a": {"y": null, "x": "s"}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a":{"x":"s","y":null},"b":[1.5,2]}"#).unwrap();
        assert_eq!(digest_value(&a), digest_value(&b));
        let c: Value = serde_json::from_str(r#"{"a":{"x":"s","y":null},"b":[1.5000000000000002,2]}"#).unwrap();
        assert_ne!(digest_value(&a), digest_value(&c));
        assert_eq!(canonical(&a), r#"{"a":{"x":"s","y":null},"b":[1.5,2]}"#);
    }

    #[test]
    fn the_digest_of_nothing_is_the_published_one() {
        // FIPS 180-2's SHA-256 of the empty message.
        assert_eq!(sha256_hex(b""), "sha256:e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    }
}
