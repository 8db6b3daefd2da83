//! How a `[synthesis]` error reads: the key named, a number shown as the user would write it,
//! the closest known name suggested.

use crate::error::SynthError;

/// The edit distance (insertions, deletions, substitutions) between `a` and `b`.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb { prev } else { 1 + prev.min(row[j]).min(row[j + 1]) };
            prev = cur;
        }
    }
    row[b.len()]
}

/// `" (did you mean `x`?)"` for the candidate closest to `word`, if one is close: at most two
/// edits (and fewer than the word's letters), or one is the start of the other
/// (`bisection_tolerance` for `bisection_tol`).
pub(super) fn suggestion<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let len = word.chars().count();
    let close = |c: &str| {
        let d = edit_distance(word, c);
        let prefix = len >= 4 && c.len() >= 4 && (c.starts_with(word) || word.starts_with(c));
        (d > 0 && d <= 2 && d < len) || (d > 0 && prefix)
    };
    let best = candidates.into_iter().filter(|c| close(c)).min_by_key(|c| edit_distance(word, c));
    best.map_or_else(String::new, |c| format!(" (did you mean `{c}`?)"))
}

/// `x` as the user would write it: plain for ordinary magnitudes, in exponent form for tiny
/// or huge ones (`1e-300`, not three hundred zeros).
pub(crate) fn show(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

pub(super) fn err(key: &str, msg: impl std::fmt::Display) -> SynthError {
    SynthError::Spec(format!("[synthesis].{key}: {msg}"))
}
