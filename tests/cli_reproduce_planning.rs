//! `funnel reproduce --planning` on the committed generator files (copied into its output
//! folder; only the two generators synthesised to contain another's funnel — the U-turn's
//! stopping generator and the evasive manoeuvre's return generator — are synthesised, from
//! the committed ones they contain): a few reach-avoid seeds and the evasive
//! manoeuvre, whose row must say both generators alone are infeasible and the sequence
//! certified and checked, the U-turn and the waypoint reach-avoid, certified and checked, each
//! row's plan file passed by `funnel check-plan`; and the library comparison on its coarse grid.

use std::path::Path;
use std::process::Command;

/// Runs `funnel reproduce --planning ARGS --out DIR`, DIR holding the committed generators
/// under the names `funnel reproduce` writes; its stdout (the command must succeed) and DIR.
fn reproduce(tag: &str, args: &[&str]) -> (String, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("funnel-repro-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (from, to) in [
        ("pendulum_theta09.json", "pendulum_theta09.json"),
        ("bicycle.json", "bicycle.json"),
        ("bicycle_accelerating.json", "bicycle_accelerating.json"),
    ] {
        std::fs::copy(root.join("tests/fixtures").join(from), dir.join(to)).unwrap();
    }
    let out = Command::new(env!("CARGO_BIN_EXE_funnel"))
        .args(["reproduce", "--planning"])
        .args(args)
        .args(["--out", dir.to_str().unwrap()])
        .current_dir(root)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    (text, dir)
}

#[test]
fn the_planning_rows_are_reproduced() {
    let (text, dir) = reproduce("planning", &["--seeds", "3", "--trials", "100", "--no-library"]);
    assert!(text.contains("3/3 found") && text.contains("3/3 pass check-plan"), "{text}");
    assert!(text.contains("A alone Infeasible, B alone Infeasible"), "{text}");
    assert!(text.contains("certified yes") && text.contains("check-plan PASS (100 runs: 0 above"), "{text}");
    assert_eq!(text.matches("(sound)").count(), 2, "{text}");
    // The U-turn: three legs, the first entered below the whole funnel, both waypoint rows
    // certified and checked.
    let uturn = text.lines().find(|l| l.contains("U-turn")).expect("the U-turn row");
    assert!(uturn.contains("legs (generator, duration, entry level): 0 for 0.35 s"), "{uturn}");
    assert!(uturn.contains("2 for 0.35 s (entry level 1.000)"), "{uturn}");
    let waypoint = text.lines().find(|l| l.contains("reach-avoid by waypoints")).expect("the waypoint row");
    for row in [uturn, waypoint] {
        assert!(row.contains("certified yes") && row.contains("check-plan PASS (100 runs"), "{row}");
    }
    // The stopping generator was synthesised to contain the manoeuvring funnel (it was not in
    // the folder), and every row wrote its plan and pictures, named in the table; the plan files
    // pass `funnel check-plan` on their own.
    assert!(dir.join("bicycle_stopping_uturn.json").exists() && dir.join("pendulum_contains_theta09.json").exists());
    for stem in ["reach_avoid", "pendulum_evasive", "uturn", "reach_avoid_waypoints"] {
        let plan = dir.join(format!("{stem}.plan.json"));
        assert!(text.contains(&format!("files {} (.svg, .mcap)", plan.display())), "{stem}: {text}");
        for ext in ["svg", "mcap"] {
            let f = dir.join(format!("{stem}.{ext}"));
            assert!(std::fs::metadata(&f).is_ok_and(|m| m.len() > 100), "{}", f.display());
        }
        let out = Command::new(env!("CARGO_BIN_EXE_funnel"))
            .args(["check-plan", plan.to_str().unwrap(), "--trials", "50"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{stem}: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The library comparison on the coarse grid (6 targets × 2 speeds): the generator and the RRT
/// solve every case, each library reference covers only its own start speed (its funnel is
/// smaller than the generator's: c < 1 for both speeds), so the library needs at least one
/// reference per speed and target group and never more than the candidates.
#[test]
fn the_library_comparison_runs_on_a_coarse_grid() {
    let (text, dir) = reproduce("library", &["--seeds", "1", "--trials", "10", "--coarse-library"]);
    std::fs::remove_dir_all(&dir).unwrap();
    let row = text.lines().find(|l| l.contains("funnel-library comparison")).expect("the library row");
    assert!(row.contains("12 cases, 0 impossible") && row.contains("12/12 solved"), "{row}");
    let levels: Vec<f64> = ["1: ", "1.5: "]
        .iter()
        .map(|k| row.split(k).nth(1).unwrap().split([',', ')']).next().unwrap().trim().parse().unwrap())
        .collect();
    assert!(levels.iter().all(|&c| c > 0.0 && c < 1.0), "{levels:?}");
    let size: usize =
        row.split("greedy cover of them with ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!((2..=12).contains(&size), "{row}");
}
