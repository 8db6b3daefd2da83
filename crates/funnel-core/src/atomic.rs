//! Atomic file writes: a file is either its old self or completely the new one, never a torn
//! mixture, whatever fails (a full disk, a killed process).
//!
//! The bytes go to a fresh temporary file `.<name>.tmp-<pid>-<n>` in the target's folder (the
//! same file system, so the rename cannot degrade into a copy), which is flushed and synced
//! before it is renamed over the target. On any error the temporary file is removed and the
//! target is left as it was. The folder is synced afterwards on a best-effort basis so that the
//! rename itself survives a crash; a file system that cannot sync folders does not fail the
//! write.

use crate::error::{CoreError, Result};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically (see the module doc), creating a missing parent folder
/// first; the error names the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_io(path, bytes).map_err(|e| CoreError::Io { path: path.display().to_string(), message: e.to_string() })
}

/// [`write_atomic`] with the bare I/O error, for callers that name the path in their own
/// error type.
pub fn write_atomic_io(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // Distinguishes concurrent writers in one process (threads share the pid).
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    if path.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a folder, not a file"));
    }
    let Some(name) = path.file_name() else {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file"));
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        // `create_new`: never truncate a file this call did not create.
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    match result {
        Ok(()) => {
            if let Ok(d) = std::fs::File::open(dir) {
                let _ = d.sync_all();
            }
            Ok(())
        }
        Err(e) => {
            // The temporary file may not exist (creation failed); either way nothing is left.
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("funnel-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("gen.json");
        write_atomic(&target, b"old").unwrap();
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // Writing over a folder fails, names the path and touches nothing.
        let e = write_atomic(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("folder") && e.contains("funnel-atomic"), "{e}");
        // A missing parent folder is created.
        write_atomic(&dir.join("sub/deeper/plan.json"), b"p").unwrap();
        // A parent that is a file cannot be created: an error, the old file intact.
        let e = write_atomic(&target.join("x.json"), b"y").unwrap_err().to_string();
        assert!(e.contains("gen.json"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
