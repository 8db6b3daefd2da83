"""The waypoint planner from Python (``funnelgen.plan_waypoints``): the U-turn with the
accelerating, manoeuvring and stopping generators, certified and re-checked on the true car from
the entry level; the reach-avoid scene through its waypoints; a failed search and bad arguments
raise ``FunnelError`` with the reason (docs/PYTHON.md)."""

from pathlib import Path

import pytest

import funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
FIX = ROOT / "tests" / "fixtures"
SCENES = ROOT / "examples" / "scenes"


def uturn_generators() -> list[fg.FunnelGenerator]:
    names = ("bicycle_accelerating.json", "bicycle.json", "bicycle_stopping.json")
    return [fg.FunnelGenerator.load(FIX / f) for f in names]


def test_the_uturn_chains_accelerating_manoeuvring_and_stopping_funnels() -> None:
    scene = fg.Scene.load(SCENES / "uturn.json")
    assert len(scene.waypoints) == 3 and scene.waypoints[2][3] == 0.0
    r = fg.plan_waypoints(scene, uturn_generators())
    assert r.certified and r.problems == []
    assert [leg["generator"] for leg in r.legs] == [0, 1, 2]
    assert set(r.legs[0]) == {"generator", "clock0", "duration", "entry_level", "path"}
    assert 0.0 < r.entry_level < 1.0 and r.legs[0]["entry_level"] == r.entry_level
    assert r.legs_evaluated >= len(r.legs) and r.seconds > 0
    assert r.plan.stats["planner"] == "waypoints" and r.plan.certified
    assert "WaypointResult(certified=True, legs=[0, 1, 2]" in repr(r)
    # The checker, from the plan alone, starts its runs on and inside {V̂ ≤ r₀β}.
    report = r.plan.check(trials=100)
    assert report.passed, report.problems
    assert report.start_level is not None and abs(report.start_level - r.entry_level) < 1e-6


def test_the_reach_avoid_scene_is_planned_through_its_waypoints() -> None:
    scene = fg.Scene.load(SCENES / "reach_avoid_waypoints.json")
    r = fg.plan_waypoints(scene, fg.FunnelGenerator.load(FIX / "bicycle.json"))
    assert r.certified, r.problems
    assert len(r.legs) == 4 == len(scene.waypoints)
    assert all(leg["generator"] == 0 for leg in r.legs)


def test_a_failed_search_and_bad_arguments_raise_funnel_error() -> None:
    scene = fg.Scene.load(SCENES / "uturn.json")
    bicycle = fg.FunnelGenerator.load(FIX / "bicycle.json")
    with pytest.raises(fg.NoPlanFound, match="no chain"):
        fg.plan_waypoints(scene, [bicycle])
    gens = uturn_generators()
    with pytest.raises(fg.FunnelError, match="max_dt"):
        fg.plan_waypoints(scene, gens, max_dt="x")  # type: ignore[arg-type]
    with pytest.raises(fg.FunnelError, match="turn_widths"):
        fg.plan_waypoints(scene, gens, turn_widths=[0.5])
    with pytest.raises(fg.FunnelError, match="turn_widths"):
        fg.plan_waypoints(scene, gens, turn_widths=1.5)  # type: ignore[arg-type]
    with pytest.raises(fg.FunnelError, match=r"turn_widths\[1\]"):
        fg.plan_waypoints(scene, gens, turn_widths=[1.0, "wide"])  # type: ignore[list-item]
    with pytest.raises(fg.FunnelError, match="headings"):
        fg.plan_waypoints(scene, gens, headings=-1)
    with pytest.raises(fg.FunnelError, match="clocks"):
        fg.plan_waypoints(scene, gens, clocks=-1)
    # One grid interval: the clocks are both ends, which is where the U-turn's legs sit.
    assert fg.plan_waypoints(scene, gens, clocks=1).certified
    with pytest.raises(fg.FunnelError, match="max_expansions"):
        fg.plan_waypoints(scene, gens, max_expansions=2.5)  # type: ignore[arg-type]
    with pytest.raises(fg.FunnelError, match="max_expansions"):
        fg.plan_waypoints(scene, gens, max_expansions=0)
    with pytest.raises(fg.FunnelError, match="allow_uncertified"):
        fg.plan_waypoints(scene, gens, allow_uncertified="yes")  # type: ignore[arg-type]
    with pytest.raises(fg.FunnelError, match="no waypoints"):
        fg.plan_waypoints(fg.Scene.load(SCENES / "reach_avoid.json"), gens)
    with pytest.raises(fg.FunnelError, match="scene"):
        fg.plan_waypoints(None, gens)  # type: ignore[arg-type]
    with pytest.raises(fg.FunnelError, match="generators"):
        fg.plan_waypoints(scene, [])
