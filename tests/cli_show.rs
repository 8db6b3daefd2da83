//! `funnel show`: what a generator file holds, printed and drawn; bad input exits 1 naming the
//! problem and writes nothing.

mod common;
use common::funnel;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("show", name)
}

const GEN: &str = "tests/fixtures/bicycle.json";

#[test]
fn the_vehicle_generator_is_printed_and_drawn() {
    let svg = tmp("bicycle.svg");
    let (code, out, err) = funnel(&["show", GEN, "--svg", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    for want in ["v_r", "u_r2", "[-0.675781, 0.675781]", "β = 1", "K̂_u1", "K̂_u2", "certified         yes", "10000 runs"]
    {
        assert!(out.contains(want), "missing `{want}` in\n{out}");
    }
    // The funnel's half-width in e_along is √(Σ_00) of the projection; the fixture's V̂ has no
    // x_r terms, so it is a number: 0.1075 (e_along) and 0.1026 (e_cross), inside E = ±0.3.
    assert!(out.contains("e_along           ±0.1075"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let sections = text.split("<g id=\"sections\">").nth(1).unwrap().split("</g>").next().unwrap();
    assert_eq!(sections.matches("<ellipse").count(), 5, "five sections over v_r");
    assert!(text.contains("id=\"tracking\"") && text.contains("v_r = 2.500"));
    // V̂ does not depend on v_r: the sections coincide, and the caption says so.
    assert!(text.contains("does not depend on v_r"));
}

#[test]
fn bad_input_names_the_problem_and_writes_nothing() {
    let svg = tmp("never.svg");
    let (code, _, err) = funnel(&["show", "tests/fixtures/nowhere.json", "--svg", svg.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("nowhere.json"), "{err}");
    assert!(!svg.exists());
    let (code, _, err) = funnel(&["show", GEN, "--svg", GEN]);
    assert_eq!(code, 1, "the output may not be the input");
    assert!(err.contains(GEN), "{err}");
    let not_json = tmp("not.json");
    std::fs::write(&not_json, "{\"format\": \"funnelgen.generator/1\"").unwrap();
    let (code, _, err) = funnel(&["show", not_json.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("not valid JSON"), "{err}");
}
