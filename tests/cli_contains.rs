//! Switch-aware synthesis (`[synthesis].contains`) through `funnel synth`: the stopping
//! generator required to contain the manoeuvring funnel from clock 0.6 does, by the planner's
//! own switching test, where the same spec without the requirement does not; and every way the
//! requirement cannot be met or read is refused naming the entry, with nothing written.

mod common;
use common::{fresh_folder, funnel, s};
use funnel_core::FunnelGenerator;
use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn folder(test: &str) -> PathBuf {
    fresh_folder("contains", test)
}

fn root(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The largest level of the stopping funnel `stop` that the manoeuvring funnel `m` reaches, over
/// the clocks 0.6, 0.65, …, 1 (the planner's switching test: `ρ²`).
fn worst_level(m: &FunnelGenerator, stop: &FunnelGenerator) -> f64 {
    let (em, es) = (m.evaluator().unwrap(), stop.evaluator().unwrap());
    (0..=8)
        .map(|k| {
            let t = 0.6 + 0.05 * k as f64;
            let xr = [0.0, 0.0, 0.0, 1.5 * (1.0 - t)];
            let rho = funnel_rrt::switching::inclusion_ratio(&em, 0.0, &es, t, &xr).unwrap();
            rho * rho
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_stopping_funnel_synthesised_to_contain_the_manoeuvring_one_does() {
    let dir = folder("uturn");
    // The committed manoeuvring generator, beside the spec that names it.
    std::fs::copy(root("tests/fixtures/bicycle.json"), dir.join("bicycle.json")).unwrap();
    let spec = dir.join("stopping.toml");
    std::fs::copy(root("examples/bicycle_stopping_uturn.toml"), &spec).unwrap();
    let out = dir.join("stopping.json");
    let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
    assert_eq!(code, 0, "{stdout}{err}");
    // The summary re-checks the requirement with the switching test and names the margins.
    assert!(stdout.contains("contains `bicycle.json` (level 1) (t = 0.6)"), "{stdout}");
    let line = stdout.lines().find(|l| l.contains("it reaches level")).unwrap_or_else(|| panic!("{stdout}"));
    let reached: f64 = line.split("it reaches level ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(reached < 1.0, "{line}");
    let m = FunnelGenerator::load(&dir.join("bicycle.json")).unwrap();
    let with = FunnelGenerator::load(&out).unwrap();
    assert!(with.certificate.is_certified());
    let level = worst_level(&m, &with);
    // The requirement holds with its 0.1 % back-off: the level stays below 1 − 10⁻³ (to the
    // switching test's rounding).
    assert!(level <= 1.0 - 1e-3 + 1e-9, "the contained funnel reaches level {level}");
    assert!((level - reached).abs() < 0.05, "{level} against the summary's {reached}");
    // `funnel check` re-proves the file without the other generator: the requirement shaped
    // V̂, the proof is the decrease condition's.
    let (code, stdout, err) = funnel(&["check", s(&out)]);
    assert_eq!(code, 0, "{stdout}{err}");

    // The same spec without the requirement: the manoeuvring funnel pokes out somewhere in the
    // window, so the requirement is what makes the switch sound.
    let plain = dir.join("plain.json");
    let (code, stdout, err) = funnel(&["synth", s(&root("examples/bicycle_stopping.toml")), "-o", s(&plain)]);
    assert_eq!(code, 0, "{stdout}{err}");
    let without = worst_level(&m, &FunnelGenerator::load(&plain).unwrap());
    assert!(without > 1.0, "without the requirement the funnel already contains it (level {without})");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_requirement_that_cannot_hold_or_be_read_is_refused_naming_the_entry() {
    let dir = folder("refusals");
    let scalar = std::fs::read_to_string(root("tests/fixtures/scalar.toml")).unwrap();
    // B: the scalar system's funnel, tracking box 0.2 (half-width just under 0.2).
    let b_spec = dir.join("b.toml");
    std::fs::write(&b_spec, &scalar).unwrap();
    let (code, stdout, err) = funnel(&["synth", s(&b_spec), "-o", s(&dir.join("b.json"))]);
    assert_eq!(code, 0, "{stdout}{err}");
    // A copy of B with β edited: refused by its seal when read.
    let edited = std::fs::read_to_string(dir.join("b.json")).unwrap().replacen("\"beta\": 1.0", "\"beta\": 0.5", 1);
    assert!(edited.contains("\"beta\": 0.5"));
    std::fs::write(dir.join("edited.json"), edited).unwrap();
    std::fs::copy(root("tests/fixtures/pendulum_theta05.json"), dir.join("pendulum.json")).unwrap();
    let wide = scalar.replace("tracking = { x = [-0.2, 0.2] }", "tracking = { x = [-0.3, 0.3] }");
    for (tracking, entry, words) in [
        // A tracking box narrower than B's funnel: nothing inside it contains B.
        (
            "[-0.15, 0.15]",
            r#"{ generator = "b.json" }"#,
            &["contains[0]", "|e_x| = 0.19", "beyond this spec's tracking box (0.15)"][..],
        ),
        (
            "[-0.3, 0.3]",
            r#"{ generator = "missing.json" }"#,
            &["contains[0].generator", "cannot read", "missing.json"][..],
        ),
        ("[-0.3, 0.3]", r#"{ generator = "edited.json" }"#, &["contains[0].generator", "`beta`"][..]),
        (
            "[-0.3, 0.3]",
            r#"{ generator = "pendulum.json" }"#,
            &["contains[0].generator", "the errors (e_theta, e_omega)", "the same errors"][..],
        ),
        ("[-0.3, 0.3]", r#"{ generator = "b.json", level = 0 }"#, &["contains[0].level", "(0, 1]"][..]),
        ("[-0.3, 0.3]", r#"{ generator = "b.json", clock = [0, 1] }"#, &["contains[0].clock", "time-invariant"][..]),
        ("[-0.3, 0.3]", r#"{ generator = "b.json", levle = 1 }"#, &["contains[0].levle", "unknown key"][..]),
        ("[-0.3, 0.3]", r#"{ level = 1 }"#, &["contains[0].generator", "missing"][..]),
    ] {
        let text = format!(
            "{}contains = [{entry}]\n",
            wide.replace("tracking = { x = [-0.3, 0.3] }", &format!("tracking = {{ x = {tracking} }}"))
        );
        let spec = dir.join("a.toml");
        std::fs::write(&spec, text).unwrap();
        let out = dir.join("a.json");
        let (code, stdout, err) = funnel(&["synth", s(&spec), "-o", s(&out)]);
        assert_eq!(code, 1, "{entry}: {stdout}{err}");
        for w in words {
            assert!(err.contains(w), "{entry}: `{w}` missing from: {err}");
        }
        assert!(!err.contains("SDP sizes"), "{entry}: refused only after work began: {err}");
        assert!(!out.exists(), "{entry}: a file was written");
    }
    // Within the box, B is contained; the path is read from `--generators` as well.
    let spec = dir.join("sub").join("a.toml");
    std::fs::create_dir_all(spec.parent().unwrap()).unwrap();
    std::fs::write(&spec, format!("{wide}contains = [{{ generator = \"b.json\", level = 0.5 }}]\n")).unwrap();
    let out = dir.join("a.json");
    let (code, stdout, err) = funnel(&["synth", s(&spec), "--generators", s(&dir), "-o", s(&out)]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(stdout.contains("contains `b.json` (level 0.5)"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}
