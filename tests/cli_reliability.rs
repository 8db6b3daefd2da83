//! The CLI with a user's mistakes and a machine's failures: spec mistakes are exit 1 with the
//! key and the reason on stderr and no file written; output paths are checked before the work;
//! `funnel verify` refuses nonsense runs; one validation path for generator files; and a
//! generator file survives a full disk during `funnel synth -o` and `funnel verify`.
//!
//! The full-disk tests mount a 200 KiB tmpfs, which needs root; without it they print why
//! they were skipped.

mod common;
use common::{fresh_folder, funnel, s};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The scalar system `ẋ = u + d` (`|u| ≤ 1`, `|d| ≤ 0.3`) with a `[synthesis]` table that
/// certifies in well under a second.
const SCALAR: &str = include_str!("fixtures/scalar.toml");

/// A fresh folder for one test.
fn folder(test: &str) -> PathBuf {
    fresh_folder("reliability", test)
}

/// Temporary files the atomic writer or the output check could have left in `dir`.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-") || n.contains(".probe-"))
        .collect()
}

#[test]
fn spec_mistakes_are_exit_1_naming_the_key_and_nothing_is_written() {
    let dir = folder("spec");
    for (from, to, words) in [
        (
            "tracking = { x = [-0.2, 0.2] }",
            "tracking = { x = [0.1, 0.1] }",
            &["[synthesis].tracking.x", "must contain 0"][..],
        ),
        (
            "tracking = { x = [-0.2, 0.2] }",
            "tracking = { x = [-1e-300, 1e-300] }",
            &["[synthesis].tracking.x", "radius", "1e-300"][..],
        ),
        (
            "region_max = { x_r = [-5, 5],",
            "region_max = { x_r = [-1e308, 1e308],",
            &["[synthesis].region_max.x_r", "1e308", "beyond ±1e6"][..],
        ),
        ("u = [-1, 1]", "u = [-1e308, 1e308]", &["[system.bounds].u", "1e308"][..]),
        (
            "tracking = { x = [-0.2, 0.2] }",
            "tracking = { x = [-0.2, 0.2], e_x = [-0.1, 0.1] }",
            &["[synthesis].tracking.", "given twice", "`e_x`"][..],
        ),
        ("degree_k = 1", "degre_k = 1", &["[synthesis].degre_k", "did you mean `degree_k`?"][..]),
        (
            "states = [\"x_r\"]",
            "states = [\"w_0\"]",
            &["[reference].states", "`w_0`", "reserved", "Taylor remainders"][..],
        ),
        ("degree_k = 1", "degree_k = 1\nmax_gram_order = 3", &["[synthesis].max_gram_order", "order up to"][..]),
    ] {
        assert!(SCALAR.contains(from), "{from}");
        let spec = dir.join("spec.toml");
        std::fs::write(&spec, SCALAR.replacen(from, to, 1)).unwrap();
        let out = dir.join("gen.json");
        let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
        assert_eq!(code, 1, "{to}: {stdout}{err}");
        for w in words {
            assert!(err.contains(w), "{to}: `{w}` missing from stderr: {err}");
        }
        for never in ["malformed SOS program", "LQR", "solver"] {
            assert!(!err.contains(never), "{to}: reported as `{never}`: {err}");
        }
        assert!(!out.exists(), "{to}: a file was written");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A chain of `n` integrators with a nonlinear last equation, a box on every state: a spec
/// whose SOS programs grow quickly with `n`.
fn chain_spec(n: usize) -> String {
    let xs: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
    let rs: Vec<String> = (1..=n).map(|i| format!("r{i}")).collect();
    let quoted = |v: &[String]| v.iter().map(|x| format!("\"{x}\"")).collect::<Vec<_>>().join(", ");
    let mut t = format!(
        "[system]\nname = \"chain{n}\"\nstates = [{}]\ninputs = [\"u\"]\ndisturbances = []\nerror = \"difference\"\n[system.dynamics]\n",
        quoted(&xs)
    );
    for i in 0..n - 1 {
        t += &format!("{} = \"{}\"\n", xs[i], xs[i + 1]);
    }
    t += &format!("{} = \"u + 0.1*sin({})*cos(x1)\"\n", xs[n - 1], xs.join("+"));
    t += "[system.bounds]\nu = [-3, 3]\n";
    t += &format!("[reference]\nstates = [{}]\ninputs = [\"u_r\"]\n[reference.dynamics]\n", quoted(&rs));
    for i in 0..n - 1 {
        t += &format!("{} = \"{}\"\n", rs[i], rs[i + 1]);
    }
    t += &format!("{} = \"u_r\"\n[synthesis]\n", rs[n - 1]);
    let boxes = |v: &[String], b: &str| v.iter().map(|x| format!("{x} = {b}")).collect::<Vec<_>>().join(", ");
    t += &format!("tracking = {{ {} }}\n", boxes(&xs, "[-0.2, 0.2]"));
    t += &format!("nominal = {{ {}, u_r = 0.0 }}\n", boxes(&rs, "0.0"));
    t += &format!("region_max = {{ {}, u_r = [-1, 1] }}\n", boxes(&rs, "[-0.5, 0.5]"));
    t + "horizon = \"infinite\"\ndegree_v = 2\n"
}

/// A spec too large for the machine is refused by its size estimate, before the SOS programs
/// are formulated (a 16-state chain took 35 s of sign-symmetry enumeration to reach the same
/// refusal), naming the limit and the key that raises it; nothing is written.
#[test]
fn a_very_large_spec_is_refused_by_its_size_estimate() {
    let dir = folder("large");
    let spec = dir.join("chain16.toml");
    std::fs::write(&spec, chain_spec(16)).unwrap();
    let out = dir.join("gen.json");
    let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
    assert_eq!(code, 1, "{stdout}{err}");
    for w in ["[synthesis].max_gram_order", "too large", "order up to 231", "MiB of dense KKT blocks"] {
        assert!(err.contains(w), "`{w}` missing from stderr: {err}");
    }
    assert!(!err.contains("SDP sizes") && !err.contains("start ["), "work began: {err}");
    assert!(!out.exists() && leftovers(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_paths_are_checked_before_the_synthesis() {
    let dir = folder("paths");
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SCALAR).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    for (out, why) in [
        (dir.clone(), "is a folder"),
        (spec.clone(), "is the input file"),
        (dir.join(".").join("spec.toml"), "is the input file"),
        (file.join("gen.json"), "is not a folder"),
    ] {
        let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
        assert_eq!(code, 1, "{}: {stdout}{err}", out.display());
        assert!(err.contains(why), "{}: {err}", out.display());
        // Refused before the SDP sizes were announced, i.e. before any work.
        assert!(!err.contains("SDP sizes") && !stdout.contains("synthesis summary"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&spec).unwrap(), SCALAR, "the spec must be untouched");
    // A missing folder is created, and the generator lands in it.
    let out = dir.join("new/deeper/gen.json");
    let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(err.contains("SDP sizes (estimated upper bounds)"), "the size estimate is announced: {err}");
    funnel_core::FunnelGenerator::load(&out).unwrap();
    assert!(leftovers(out.parent().unwrap()).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn outputs_are_regular_files_each_its_own_and_never_an_input() {
    let dir = folder("outputs");
    let scene = "examples/scenes/reach_avoid.json";
    let gen = "tests/fixtures/bicycle.json";
    let plan = |extra: &[&str]| {
        let mut args = vec!["plan", scene, "-g", gen];
        args.extend_from_slice(extra);
        funnel(&args)
    };
    // A device node is not replaced by a regular file.
    let (code, out, err) = plan(&["-o", "/dev/null"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("`/dev/null` exists and is not a regular file (a character device)"), "{err}");
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    // Nor a FIFO, which a write would block on.
    let fifo = dir.join("fifo");
    if Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false) {
        let (code, _, err) = plan(&["--svg", s(&fifo)]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("is not a regular file (a FIFO)"), "{err}");
        assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    }
    // Two outputs of one command that are the same file, also through another spelling.
    let same = dir.join("plan.json");
    let again = dir.join(".").join("plan.json");
    let (code, _, err) = plan(&["-o", s(&same), "--svg", s(&again)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("are the same file"), "{err}");
    assert!(!same.exists(), "nothing is written when the outputs clash");
    // dwell: a generator named by --into is read, so it cannot be the output.
    let a = dir.join("a.json");
    let b = dir.join("b.json");
    std::fs::copy("tests/fixtures/bicycle.json", &a).unwrap();
    std::fs::copy("tests/fixtures/bicycle_stopping.json", &b).unwrap();
    let before = std::fs::read(&b).unwrap();
    let (code, _, err) = funnel(&["dwell", s(&a), "--into", s(&b), "-o", s(&b)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("is the input file"), "{err}");
    assert_eq!(std::fs::read(&b).unwrap(), before, "the --into generator is untouched");
    assert!(leftovers(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_key_named_twice_is_refused_naming_the_key() {
    let dir = folder("duplicate-keys");
    // A generator whose `beta` appears twice (the second, halved, would win silently).
    let text = std::fs::read_to_string("tests/fixtures/bicycle.json").unwrap();
    let twice = text.replacen("\"beta\":", "\"beta\": 0.5,\n  \"beta\":", 1);
    assert_ne!(twice, text);
    let gen = dir.join("gen.json");
    std::fs::write(&gen, &twice).unwrap();
    let (code, out, err) = funnel(&["show", s(&gen)]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("the key `beta` appears twice"), "{err}");
    // A scene whose start appears twice.
    let scene = std::fs::read_to_string("examples/scenes/reach_avoid.json").unwrap();
    let twice = scene.replacen("\"start\":", "\"start\": [0, 0, 0, 1], \"start\":", 1);
    let path = dir.join("scene.json");
    std::fs::write(&path, &twice).unwrap();
    let (code, _, err) = funnel(&["plan", s(&path), "-g", "tests/fixtures/bicycle.json"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the key `start` appears twice"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
    // A 3D scene with its start twice, and a planar car's generator for a 3D scene: each
    // refused naming the problem.
    let forest = std::fs::read_to_string("examples/scenes/robots/quadrotor_forest3d.json").unwrap();
    let twice = forest.replacen("\"start\":", "\"start\": [0, 0, 0, 0, 0, 0], \"start\":", 1);
    assert_ne!(twice, forest);
    let dir = folder("duplicate-keys-3d");
    let path = dir.join("forest.json");
    std::fs::write(&path, &twice).unwrap();
    let (code, _, err) = funnel(&["plan", s(&path), "-g", "tests/fixtures/robots/quadrotor.json"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the key `start` appears twice"), "{err}");
    let (code, _, err) =
        funnel(&["plan", "examples/scenes/robots/quadrotor_forest3d.json", "-g", "tests/fixtures/bicycle.json"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("has 6 entries") && err.contains("bicycle"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn counts_and_steps_have_caps_checked_before_the_work() {
    let (code, _, err) = funnel(&[
        "plan",
        "examples/scenes/pendulum_evasive.json",
        "-g",
        "tests/fixtures/pendulum_theta05_dwell.json",
        "-g",
        "tests/fixtures/pendulum_theta09_dwell.json",
        "--sequence",
        "0,1,0",
        "--dt",
        "1e-300",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("MAX_TRAJOPT_STEPS") && err.contains("use a larger dt"), "{err}");
    let (code, _, err) =
        funnel(&["plan", "examples/scenes/reach_avoid.json", "-g", "tests/fixtures/bicycle.json", "--runs", "1e10"]);
    assert_eq!(code, 2, "not a whole number: a usage error, {err}");
    let (code, _, err) = funnel(&[
        "plan",
        "examples/scenes/reach_avoid.json",
        "-g",
        "tests/fixtures/bicycle.json",
        "--runs",
        "10000000000",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("MAX_RUNS"), "{err}");
    let dir = folder("caps");
    let out = dir.join("ladder.json");
    let (code, _, err) = funnel(&[
        "dwell",
        "tests/fixtures/bicycle.json",
        "--into",
        "tests/fixtures/bicycle_stopping.json",
        "--rungs",
        "100000",
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("MAX_RUNGS"), "{err}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The hand-certified double-integrator generator of tests/fixtures.
const FIXTURE: &str = include_str!("fixtures/double_integrator_lqr.json");

#[test]
fn verify_refuses_nonsense_runs_naming_the_flag_and_the_limit() {
    let dir = folder("verify-flags");
    let g = dir.join("gen.json");
    std::fs::write(&g, FIXTURE).unwrap();
    for (flags, words) in [
        (&["--trials", "0"][..], &["--trials", "trials = 0"][..]),
        (&["--duration", "0.001"][..], &["duration = 0.001", "shorter than one integration step", "dt = 0.002"][..]),
        (&["--duration", "0"][..], &["duration = 0"][..]),
        (&["--duration", "NaN"][..], &["duration = NaN", "finite"][..]),
        (&["--duration", "inf"][..], &["duration = inf"][..]),
        (&["--duration=-3"][..], &["duration = -3"][..]),
        (&["--duration", "1e5"][..], &["duration = 100000", "1e6", "steps"][..]),
        (&["--trials", "100000000"][..], &["trials = 100000000", "1e10", "RK4 steps"][..]),
    ] {
        let mut args = vec!["verify", s(&g)];
        args.extend_from_slice(flags);
        let (code, stdout, err) = funnel(&args);
        assert_eq!(code, 1, "{flags:?}: {stdout}{err}");
        for w in words {
            assert!(err.contains(w), "{flags:?}: `{w}` missing from: {err}");
        }
        assert_eq!(std::fs::read_to_string(&g).unwrap(), FIXTURE, "{flags:?}: the file changed");
    }
    // The duration checked is recorded.
    let (code, stdout, err) = funnel(&["verify", s(&g), "--trials", "20", "--duration", "0.5"]);
    assert_eq!(code, 0, "{stdout}{err}");
    let saved = funnel_core::FunnelGenerator::load(&g).unwrap();
    assert_eq!(saved.certificate.monte_carlo.unwrap().duration, Some(0.5));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn verify_rejects_exactly_what_load_rejects() {
    let dir = folder("one-path");
    let base: serde_json::Value = serde_json::from_str(FIXTURE).unwrap();
    let mut cases: Vec<(&str, String)> = vec![("not JSON", "{".into()), ("empty", String::new())];
    for (what, f) in [
        ("beta 0", (|g: &mut serde_json::Value| g["beta"] = 0.into()) as fn(&mut serde_json::Value)),
        ("no format", |g| {
            g.as_object_mut().unwrap().remove("format");
        }),
        ("K for two inputs", |g| g["K"] = serde_json::json!([g["K"][0].clone(), g["K"][0].clone()])),
        ("V in an unknown variable", |g| g["V"]["vars"][0] = "e_q".into()),
        ("missing region", |g| {
            g.as_object_mut().unwrap().remove("region");
        }),
        ("time-varying without horizon", |g| g["time_varying"] = true.into()),
    ] {
        let mut g = base.clone();
        f(&mut g);
        cases.push((what, g.to_string()));
    }
    for (what, text) in cases {
        let p = dir.join("gen.json");
        std::fs::write(&p, &text).unwrap();
        let load = funnel_core::FunnelGenerator::load(&p).unwrap_err().to_string();
        let (code, _, err) = funnel(&["verify", s(&p), "--trials", "5"]);
        assert_eq!(code, 1, "{what}: {err}");
        assert!(err.contains(&load), "{what}: verify says `{err}`, load says `{load}`");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), text, "{what}: the file changed");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 200 KiB tmpfs mounted at `dir`, unmounted on drop; `None` (with the reason) where mounting
/// is not permitted.
struct SmallDisk {
    dir: PathBuf,
}

impl SmallDisk {
    fn mount(dir: &Path) -> Result<SmallDisk, String> {
        std::fs::create_dir_all(dir).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=200k", "tmpfs", s(dir)])
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !out.status.success() {
            return Err(format!("mount -t tmpfs failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        Ok(SmallDisk { dir: dir.to_path_buf() })
    }

    /// Fills the file system until a write fails with "no space".
    fn fill(&self) {
        use std::io::Write;
        let mut f = std::fs::File::create(self.dir.join("filler")).unwrap();
        let block = vec![0u8; 4096];
        loop {
            match f.write_all(&block).and_then(|()| f.flush()) {
                Ok(()) => continue,
                Err(e) => {
                    assert_eq!(e.raw_os_error(), Some(28), "expected ENOSPC, got {e}");
                    break;
                }
            }
        }
        // The last partial block may have gone through; one byte more must not.
        let _ = f.sync_all();
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.dir).status();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The rescue file a failed write names on stderr (`… saved to PATH instead`), removed.
fn take_rescue(err: &str) -> Option<PathBuf> {
    let path = err.split("saved to ").nth(1)?.split(" instead").next()?;
    let p = PathBuf::from(path.trim());
    let g = funnel_core::FunnelGenerator::load(&p).ok();
    let _ = std::fs::remove_file(&p);
    g.map(|_| p)
}

#[test]
fn a_generator_survives_a_full_disk_during_verify() {
    let base = folder("full-verify");
    let dir = base.join("disk");
    let disk = match SmallDisk::mount(&dir) {
        Ok(d) => d,
        Err(why) => {
            println!("SKIPPED a_generator_survives_a_full_disk_during_verify: {why} (needs root)");
            return;
        }
    };
    // A generator file whose write-back is larger than the file (a new monte_carlo entry).
    let g = dir.join("gen.json");
    std::fs::write(&g, FIXTURE).unwrap();
    disk.fill();
    let (code, stdout, err) = funnel(&["verify", s(&g), "--trials", "20"]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(err.contains("gen.json") && err.contains("No space left on device"), "{err}");
    assert!(stdout.contains("result            PASS"), "the check itself ran: {stdout}");
    assert_eq!(std::fs::read(&g).unwrap(), FIXTURE.as_bytes(), "the generator file must be byte-identical");
    assert!(leftovers(&dir).is_empty(), "temporaries left: {:?}", leftovers(&dir));
    // The new result is not lost: it went to a rescue file elsewhere.
    assert!(take_rescue(&err).is_some(), "{err}");
    drop(disk);
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_generator_survives_a_full_disk_during_synth() {
    let base = folder("full-synth");
    let dir = base.join("disk");
    let disk = match SmallDisk::mount(&dir) {
        Ok(d) => d,
        Err(why) => {
            println!("SKIPPED a_generator_survives_a_full_disk_during_synth: {why} (needs root)");
            return;
        }
    };
    let spec = base.join("spec.toml");
    std::fs::write(&spec, SCALAR).unwrap();
    // An older generator at the target, which the new one would replace.
    let g = dir.join("gen.json");
    std::fs::write(&g, FIXTURE).unwrap();
    disk.fill();
    let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&g)]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("synthesis summary"), "the synthesis ran: {stdout}");
    assert!(err.contains("gen.json") && err.contains("No space left on device"), "{err}");
    assert_eq!(std::fs::read(&g).unwrap(), FIXTURE.as_bytes(), "the old generator must be byte-identical");
    assert!(leftovers(&dir).is_empty(), "temporaries left: {:?}", leftovers(&dir));
    assert!(take_rescue(&err).is_some(), "the new generator must be rescued: {err}");
    // Without an old file nothing appears at the target either.
    std::fs::remove_file(&g).unwrap();
    let (code, _, err) = funnel(&["synth", s(&spec), "-o", s(&g)]);
    if code == 1 {
        assert!(!g.exists() && leftovers(&dir).is_empty(), "{err}");
        take_rescue(&err);
    }
    drop(disk);
    std::fs::remove_dir_all(&base).unwrap();
}

/// Standard output closed before the command prints (`funnel show GEN --svg F | head -0`): no
/// panic, exit 0, and the file written after the printing is there (`println!` panicked at the
/// first line and lost it).
#[test]
fn a_closed_stdout_loses_no_file_and_panics_nowhere() {
    let dir = folder("closed-stdout");
    let svg = dir.join("funnel.svg");
    // A pipe whose read end is closed before the command starts: every write to it fails
    // with a broken pipe.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_funnel"))
        .args(["show", "tests/fixtures/bicycle.json", "--svg", s(&svg)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "{}", &text[..text.len().min(80)]);
}
