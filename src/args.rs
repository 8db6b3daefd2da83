//! Argument value parsers and output-path checks shared by the subcommands.

use anyhow::{anyhow, bail, Context, Result};
use funnel_core::{FunnelGenerator, Interval, NamedBox};
use std::path::{Path, PathBuf};

/// Parses `VAR=LO:HI` into a name and a checked interval.
pub(crate) fn parse_bound(text: &str) -> Result<(String, Interval)> {
    let (name, range) =
        text.split_once('=').ok_or_else(|| anyhow!("`{text}`: expected VAR=LO:HI, e.g. theta_r=-0.5:0.5"))?;
    let (lo, hi) =
        range.split_once(':').ok_or_else(|| anyhow!("`{text}`: expected VAR=LO:HI with a `:` between the bounds"))?;
    let num = |s: &str, which: &str| -> Result<f64> {
        s.trim().parse::<f64>().map_err(|_| anyhow!("`{text}`: {which} bound `{s}` is not a number"))
    };
    let name = name.trim();
    if name.is_empty() {
        bail!("`{text}`: the variable name is missing");
    }
    let iv = Interval::checked(name, num(lo, "lower")?, num(hi, "upper")?)?;
    Ok((name.to_string(), iv))
}

/// Adds every `VAR=LO:HI` of `bounds` to `into`, replacing what was there.
pub(crate) fn apply_bounds(into: &mut NamedBox, bounds: &[String]) -> Result<()> {
    for b in bounds {
        let (n, iv) = parse_bound(b)?;
        into.set(&n, iv);
    }
    Ok(())
}

/// Checks that `path` can take an output file, *before* the work that produces it: the path
/// names a file (not a folder, not empty), is none of `inputs` (reading and writing one file in
/// a command that does not mean to update it in place would lose the input), and its folder
/// exists or can be created and is writable — shown by creating and removing an empty
/// temporary file there. The error names the path and what to change.
///
/// Every command that writes a file calls it first (`funnel synth -o`, `funnel verify`, …).
/// It cannot promise the later write succeeds (the disk may fill meanwhile); the atomic writer
/// keeps the old file intact if it does not.
pub(crate) fn check_output(path: &Path, inputs: &[&Path]) -> Result<()> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        bail!("the output path is empty: give a file name, e.g. -o generator.json");
    }
    if path.is_dir() {
        bail!(
            "output `{shown}` is a folder: give a file name inside it, e.g. {}",
            path.join("generator.json").display()
        );
    }
    // Only regular files are written: the atomic writer would replace a device node, a FIFO
    // or a socket at the path with a regular file.
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            bail!("output `{shown}` exists and is not a regular file ({}): give the path of a file", kind_of(&meta));
        }
    }
    let Some(name) = path.file_name() else {
        bail!("output `{shown}` names no file (it ends in `..` or `/`): give a file name");
    };
    let dir = folder_of(path);
    if dir.exists() && !dir.is_dir() {
        bail!("output `{shown}`: `{}` is not a folder", dir.display());
    }
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("output `{shown}`: cannot create its folder `{}`", dir.display()))?;
    let target = same_file_key(&dir, name);
    for input in inputs {
        if let (Some(t), Ok(i)) = (&target, input.canonicalize()) {
            if *t == i {
                bail!("output `{shown}` is the input file `{}`: write the result to another file", input.display());
            }
        }
    }
    // A probe file shows the folder takes new files (permissions, read-only mounts), where the
    // permission bits alone would not (root ignores them; ACLs and mounts add their own rules).
    let mut probe_name = std::ffi::OsString::from(".");
    probe_name.push(name);
    probe_name.push(format!(".probe-{}", std::process::id()));
    let probe = dir.join(probe_name);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .with_context(|| format!("output `{shown}`: cannot create files in the folder `{}`", dir.display()))?;
    std::fs::remove_file(&probe).with_context(|| format!("removing the probe file {}", probe.display()))?;
    Ok(())
}

/// Checks every output of one command with [`check_output`], and that no two name the same
/// file (`-o X --svg X` would keep only the last written).
pub(crate) fn check_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<()> {
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for out in outputs {
        check_output(out, inputs)?;
        if let Some(key) = out.file_name().and_then(|name| same_file_key(&folder_of(out), name)) {
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
                bail!(
                    "the outputs `{}` and `{}` are the same file: give each output its own path",
                    first.display(),
                    out.display()
                );
            }
            seen.push((key, out));
        }
    }
    Ok(())
}

/// What a file that is not a regular file is, for the error.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    let _ = meta;
    "not a regular file"
}

/// The folder a file path lands in (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The canonical path `path` would have: its folder canonicalised, its file name appended (the
/// file itself may not exist yet).
fn same_file_key(dir: &Path, name: &std::ffi::OsStr) -> Option<PathBuf> {
    let joined = dir.canonicalize().ok()?.join(name);
    // An existing file may be a link to another: compare what it points at.
    Some(joined.canonicalize().unwrap_or(joined))
}

/// Writes `g` to `path` atomically. When that fails (a full disk, a folder removed meanwhile),
/// the work is not thrown away: the generator goes to a rescue file in the system's temporary
/// folder, and the error names both. An existing file at `path` is left as it was either way.
pub(crate) fn save_generator(g: &FunnelGenerator, path: &Path) -> Result<()> {
    let Err(e) = g.save(path) else { return Ok(()) };
    let stem = path.file_stem().map_or_else(|| "generator".into(), |s| s.to_string_lossy().into_owned());
    let rescue = std::env::temp_dir().join(format!("{stem}.rescued-{}.json", std::process::id()));
    match g.save(&rescue) {
        // The writer's error names the path: `could not write PATH: reason`.
        Ok(()) => Err(anyhow!(
            "could not write {e}; {}, and the generator was saved to {} instead",
            if path.exists() { "the existing file is unchanged" } else { "nothing was left there" },
            rescue.display()
        )),
        Err(e2) => Err(anyhow!("could not write {e}; saving the generator to {} failed too: {e2}", rescue.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_parse_and_bad_ones_are_named() {
        let (n, iv) = parse_bound("theta_r=-0.5:0.5").unwrap();
        assert_eq!((n.as_str(), iv.lo, iv.hi), ("theta_r", -0.5, 0.5));
        for (bad, why) in [
            ("theta_r", "VAR=LO:HI"),
            ("x=1", "`:`"),
            ("x=a:1", "lower bound `a`"),
            ("x=0:nan", "not a finite"),
            ("x=2:1", "empty interval"),
            ("=0:1", "name is missing"),
        ] {
            let e = format!("{:#}", parse_bound(bad).unwrap_err());
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn output_paths_are_checked_before_the_work() {
        let dir = std::env::temp_dir().join(format!("funnel-check-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("spec.toml");
        std::fs::write(&input, "x").unwrap();
        // A missing folder is created; nothing is left behind.
        let out = dir.join("new/deeper/gen.json");
        check_output(&out, &[&input]).unwrap();
        assert!(out.parent().unwrap().is_dir() && !out.exists());
        assert_eq!(std::fs::read_dir(out.parent().unwrap()).unwrap().count(), 0);
        for (path, why) in [
            (dir.clone(), "is a folder"),
            (input.clone(), "is the input file"),
            (dir.join("./spec.toml"), "is the input file"),
            (input.join("gen.json"), "is not a folder"),
            (PathBuf::new(), "empty"),
        ] {
            let e = format!("{:#}", check_output(&path, &[&input]).unwrap_err());
            assert!(e.contains(why), "{}: {e}", path.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
