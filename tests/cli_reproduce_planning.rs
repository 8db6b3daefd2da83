//! `funnel reproduce --planning` on the committed generator files (copied into its output
//! folder, so nothing is synthesised): a few reach-avoid seeds and the evasive manoeuvre, whose
//! row must say both generators alone are infeasible and the sequence certified and checked.

use std::process::Command;

#[test]
fn the_planning_rows_are_reproduced() {
    let dir = std::env::temp_dir().join(format!("funnel-repro-planning-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (from, to) in [
        ("pendulum_theta05.json", "pendulum.json"),
        ("pendulum_theta09.json", "pendulum_theta09.json"),
        ("bicycle.json", "bicycle.json"),
    ] {
        std::fs::copy(root.join("tests/fixtures").join(from), dir.join(to)).unwrap();
    }
    let out = Command::new(env!("CARGO_BIN_EXE_funnel"))
        .args([
            "reproduce",
            "--planning",
            "--seeds",
            "3",
            "--trials",
            "100",
            "--no-library",
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(root)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("3/3 found") && text.contains("3/3 pass check-plan"), "{text}");
    assert!(text.contains("A alone Infeasible, B alone Infeasible"), "{text}");
    assert!(text.contains("certified yes") && text.contains("check-plan PASS (100 runs: 0 above"), "{text}");
    assert_eq!(text.matches("(sound)").count(), 2, "{text}");
}
