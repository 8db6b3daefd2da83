//! What the CLI tests share: running the `funnel` binary and a scratch folder per test binary.
//! Each test binary compiles this module and uses part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `funnel ARGS` from the repository root: its exit code (−1 if killed), stdout, stderr.
pub(crate) fn funnel(args: &[&str]) -> (i32, String, String) {
    let out =
        Command::new(env!("CARGO_BIN_EXE_funnel")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// `name` in the scratch folder `funnel-TAG-PID` of the temporary directory (created).
pub(crate) fn tmp_in(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("funnel-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A fresh, empty scratch folder `funnel-TAG-PID-TEST` of the temporary directory (whatever an
/// earlier run left there is removed).
pub(crate) fn fresh_folder(tag: &str, test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("funnel-{tag}-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as the `&str` an argument list takes.
pub(crate) fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
