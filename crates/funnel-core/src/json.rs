//! JSON read strictly: serde keeps the last of two equal keys in an object without a word, so
//! a file that names `beta` twice would be read as whichever came last. Every file funnelgen
//! reads (generators, plans, scenes) is first walked once here, and an object that names a key
//! twice is refused, naming the key and where it stands.

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use std::collections::HashSet;
use std::fmt;

/// Checks that no object of the JSON `text` names a key twice. The error names the key by its
/// path in the document, e.g. ``the key `segments[2].dt` appears twice``; text that is not
/// JSON gets serde_json's message.
pub fn check_unique_keys(text: &str) -> Result<(), String> {
    let mut de = serde_json::Deserializer::from_str(text);
    Walk { at: &At::Root }.deserialize(&mut de).map_err(|e| e.to_string())?;
    de.end().map_err(|e| e.to_string())
}

/// Where a value stands, built only as deep as the walk goes and printed only on an error.
enum At<'a> {
    Root,
    Key(&'a At<'a>, &'a str),
    Index(&'a At<'a>, usize),
}

impl fmt::Display for At<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Root => Ok(()),
            At::Key(At::Root, k) => write!(f, "{k}"),
            At::Key(up, k) => write!(f, "{up}.{k}"),
            At::Index(up, i) => write!(f, "{up}[{i}]"),
        }
    }
}

struct Walk<'a> {
    at: &'a At<'a>,
}

impl<'de> DeserializeSeed<'de> for Walk<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Walk<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0;
        while seq.next_element_seed(Walk { at: &At::Index(self.at, i) })?.is_some() {
            i += 1;
        }
        Ok(())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if seen.contains(&key) {
                return Err(de::Error::custom(format!("the key `{}` appears twice", At::Key(self.at, &key))));
            }
            map.next_value_seed(Walk { at: &At::Key(self.at, &key) })?;
            seen.insert(key);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_named_twice_is_named_with_its_path() {
        assert_eq!(check_unique_keys(r#"{"a": 1, "b": [1, {"c": 2}], "d": {"e": null}}"#), Ok(()));
        let e = check_unique_keys(r#"{"beta": 1, "v": 2, "beta": 0.5}"#).unwrap_err();
        assert!(e.contains("the key `beta` appears twice"), "{e}");
        let e = check_unique_keys(r#"{"segments": [{"dt": 1}, {"dt": 1, "x": [], "dt": 2}]}"#).unwrap_err();
        assert!(e.contains("the key `segments[1].dt` appears twice"), "{e}");
        // The same key in two objects is no repeat.
        assert_eq!(check_unique_keys(r#"[{"k": 1}, {"k": 2}]"#), Ok(()));
        assert!(check_unique_keys("{").is_err());
        assert!(check_unique_keys("{} x").is_err(), "trailing text");
        // Deep nesting ends in serde_json's recursion limit, not a stack overflow.
        let deep = "[".repeat(100_000);
        assert!(check_unique_keys(&deep).is_err());
    }
}
