"""Planning in space from Python: a `Scene` with a workspace of 6 numbers, `plan`, `plan_many`
and `Planner` through the funnel-tree RRT in space, and the `Plan` of it (positions `(n, 3)`,
ellipsoidal cross-sections `(K, 3, 3)`, the file round trip).

The plans come from the quadrotor's generator `tests/fixtures/robots/quadrotor.json` in
`examples/scenes/robots/quadrotor_forest3d.json` (a plan takes some tens of milliseconds). The
re-check and the pictures of a plan in space are not in this build yet: the tests hold them to
the clear error they raise until they are wired.
"""

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
QUADROTOR = ROOT / "tests" / "fixtures" / "robots" / "quadrotor.json"
FOREST = ROOT / "examples" / "scenes" / "robots" / "quadrotor_forest3d.json"

# A small scene in space with every kind of obstacle the file has.
SCENE3D = {
    "workspace": [-5, -5, 0, 5, 5, 4],
    "obstacles": [
        {"box": [-1, -1, 0, 1, 1, 2]},
        {"sphere": {"center": [3, 0, 2], "radius": 0.5}},
        {"cylinder": {"center": [-3, 2], "radius": 0.4, "z": [0, 3]}, "time_window": [1.0, 3.0]},
        {"convex": [[2, 2, 0], [3, 2, 0], [2.5, 3, 0], [2.5, 2.5, 1]]},
    ],
    "start": [0, -4, 1, 0, 0, 0],
    "goal": {"box": [-0.5, 3.5, 0.5, 0.5, 4.5, 1.5]},
}


def without_timing(plan_json):
    d = json.loads(plan_json)
    d["stats"].pop("planning_ms")
    return d


@pytest.fixture(scope="module")
def quad():
    return fg.FunnelGenerator.load(str(QUADROTOR))


@pytest.fixture(scope="module")
def forest():
    return fg.Scene.load(str(FOREST))


@pytest.fixture(scope="module")
def plan3(forest, quad):
    return fg.plan(forest, quad, seed=1)


def test_a_scene_in_space_round_trips_through_dict_json_file_and_pickle(tmp_path):
    s = fg.Scene.from_dict(SCENE3D)
    assert s.dimension == 3
    assert s.coords is None
    assert s.workspace.shape == (6,)
    assert s.workspace.tolist() == SCENE3D["workspace"]
    assert s.start.tolist() == SCENE3D["start"]
    assert s.goal == SCENE3D["goal"]
    assert s.obstacles == SCENE3D["obstacles"]
    assert s.waypoints == []
    assert s.to_dict() == SCENE3D
    assert "dimension=3" in repr(s)
    again = fg.Scene.from_json(s.to_json())
    assert again.to_json() == s.to_json()
    path = tmp_path / "scene3d.json"
    s.save(path)
    assert fg.Scene.load(path).to_dict() == SCENE3D
    assert pickle.loads(pickle.dumps(s)).to_json() == s.to_json()
    # Waypoints in space are positions, optionally followed by more coordinates.
    with_waypoints = fg.Scene.from_dict({**SCENE3D, "waypoints": [[0, 3, 1], [0, 4, 1, 0]]})
    assert with_waypoints.waypoints == [[0, 3, 1], [0, 4, 1, 0]]
    # The plane's scenes are as they were.
    planar = fg.Scene.load(str(ROOT / "examples" / "scenes" / "reach_avoid.json"))
    assert planar.dimension == 2 and planar.workspace.shape == (4,)


@pytest.mark.parametrize(
    "change, why",
    [
        (lambda d: d.update(workspace=[-5, -5, 0, 5, 5]), "workspace has 5 numbers"),
        (lambda d: d["obstacles"][1]["sphere"].update(radius=-0.5), "radius -0.5; it must be positive"),
        (lambda d: d.update(colour="red"), "unknown field `colour`"),
        (lambda d: d["obstacles"][0].update(colour=1), '["box", "colour"]'),
        (lambda d: d["obstacles"][2]["cylinder"].update(z=[3, 0]), "empty height range"),
        (lambda d: d.update(goal={"convex": [[0, 0, 3], [1, 0, 3], [0, 1, 3], [0, 0, 4]]}), "cannot be a goal"),
        (lambda d: d.update(start=[0, 0, 1, 0, 0, 0]), "inside obstacle 0"),
        (lambda d: d.update(start=[0, -4]), "[x, y, z]"),
    ],
)
def test_a_malformed_scene_in_space_is_refused_naming_the_problem(change, why):
    d = json.loads(json.dumps(SCENE3D))
    change(d)
    with pytest.raises(fg.InvalidScene, match=None) as e:
        fg.Scene.from_dict(d)
    assert why in str(e.value), str(e.value)
    # The JSON reader says the same.
    with pytest.raises(fg.InvalidScene) as e:
        fg.Scene.from_json(json.dumps(d))
    assert why in str(e.value), str(e.value)


def test_a_bad_scene_in_space_names_the_obstacle_at_fault():
    d = json.loads(json.dumps(SCENE3D))
    d["obstacles"][1]["sphere"]["radius"] = -0.5
    with pytest.raises(fg.InvalidScene) as e:
        fg.Scene.from_dict(d)
    assert e.value.kind == "shape" and e.value.obstacle == 1
    assert "obstacle 1" in str(e.value)


def test_planning_the_quadrotor_forest_gives_a_plan_in_space(forest, quad, plan3):
    p = plan3
    assert p.dimension == 3
    assert p.scene.dimension == 3
    assert p.stats["planner"] == "rrt" and p.stats["seed"] == 1
    assert p.certified and p.duration > 0
    n = len(p.times)
    assert p.positions.shape == (n, 3)
    assert p.states.shape == (n, 6)
    assert p.inputs.shape[0] == n
    np.testing.assert_allclose(p.positions[0], forest.start[:3], atol=1e-9)
    lo, hi = np.array(forest.goal["box"][:3]), np.array(forest.goal["box"][3:])
    assert np.all(lo <= p.positions[-1]) and np.all(p.positions[-1] <= hi), p.positions[-1]
    assert np.all(np.diff(p.times) > 0)
    assert "dimension=3" in repr(p)


def test_the_cross_sections_in_space_are_ellipsoids_about_the_reference(plan3):
    p = plan3
    times, centres, shapes = p.sections()
    k = len(times)
    assert k > 0
    assert centres.shape == (k, 3) and shapes.shape == (k, 3, 3)
    # One per sample, in the samples' order: the reference position lies in its own section
    # (the error 0 is in every funnel), so each centre is within the section's reach of it.
    assert k == len(p.times)
    np.testing.assert_allclose(times, p.times)
    for c, s, q in zip(centres, shapes, p.positions):
        assert np.allclose(s, s.T) and np.all(np.linalg.eigvalsh(s) > 0)
        d = q - c
        assert d @ np.linalg.solve(s, d) <= 1 + 1e-9
        assert np.linalg.norm(d) <= np.sqrt(np.linalg.eigvalsh(s).max()) + 1e-9


def test_the_same_seed_gives_the_same_plan_and_the_planner_agrees(forest, quad, plan3):
    again = fg.plan(forest, quad, seed=1)
    assert without_timing(again.to_json()) == without_timing(plan3.to_json())
    planner = fg.Planner(forest, quad)
    assert planner.planner == "rrt" and "obstacles=132" in repr(planner)
    assert without_timing(planner.plan(seed=1).to_json()) == without_timing(plan3.to_json())
    outcomes = fg.plan_many(forest, quad, [1, 2])
    assert [o.success for o in outcomes] == [True, True]
    assert without_timing(outcomes[0].plan.to_json()) == without_timing(plan3.to_json())
    assert outcomes[1].plan.positions.shape[1] == 3


def test_the_tree_in_space_is_its_top_view(forest, quad):
    p = fg.plan(forest, quad, seed=2, record_tree=True)
    assert p.tree and all(e.ndim == 2 and e.shape[1] == 2 for e in p.tree)


def test_a_plan_in_space_round_trips_through_json_file_and_pickle(plan3, tmp_path):
    text = plan3.to_json()
    again = fg.Plan.from_json(text)
    assert again.dimension == 3 and again.to_json() == text
    np.testing.assert_array_equal(again.positions, plan3.positions)
    path = tmp_path / "plan3d.json"
    plan3.save(path)
    loaded = fg.Plan.load(path)
    assert loaded.to_json() == text
    assert loaded.scene.to_json() == plan3.scene.to_json()
    assert pickle.loads(pickle.dumps(plan3)).to_json() == text
    assert [g.name for g in loaded.generators] == [g.name for g in plan3.generators]
    assert loaded.segments and loaded.stats == plan3.stats


def test_a_plan_in_space_is_rechecked_and_drawn(plan3, tmp_path):
    # The re-check from the file alone: the generators, the reference, the funnel's ellipsoids
    # against the 3D scene, the goal, then closed-loop runs of the true quadrotor.
    r = plan3.check(trials=20)
    assert r.passed and r.trials == 20
    assert r.funnel_escapes == 0 and r.collisions == 0 and r.goal_misses == 0
    # The pictures: a top and a side view; Foxglove SceneUpdates with the vehicle moving.
    svg = plan3.svg()
    assert svg.startswith("<svg") and "nan" not in svg.lower()
    plan3.to_svg(tmp_path / "p.svg")
    assert (tmp_path / "p.svg").read_text() == svg
    plan3.to_mcap(tmp_path / "p.mcap")
    mcap_reader = pytest.importorskip("mcap.reader")
    with open(tmp_path / "p.mcap", "rb") as f:
        topics = {ch.topic for _, ch, _ in mcap_reader.make_reader(f).iter_messages()}
    assert {"/plan/vehicle", "/plan/funnel", "/plan/reference"} <= topics, topics


def test_the_planners_of_the_plane_refuse_a_scene_in_space(quad):
    s = fg.Scene.from_dict(SCENE3D)
    with pytest.raises(fg.FunnelError, match="optimize plans in the plane"):
        fg.optimize(s, quad)
    with pytest.raises(fg.FunnelError, match="plan_waypoints plans in the plane"):
        fg.plan_waypoints(s, quad)


def test_plotting_a_plan_in_space_points_to_its_pictures(plan3):
    plot = pytest.importorskip("funnelgen.plot")
    pytest.importorskip("matplotlib")
    with pytest.raises(fg.FunnelError, match="plot_plan draws the plane.*Plan.to_svg"):
        plot.plot_plan(plan3)
    with pytest.raises(fg.FunnelError, match="plot_scene draws the plane.*funnel show"):
        plot.plot_scene(plan3.scene)
