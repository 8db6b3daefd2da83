"""The example robots from Python (docs/ROBOTS.md): each robot's committed generator
(`tests/fixtures/robots/`, re-derived by `tests/robots.rs`) plans its slalom and forest with
`funnelgen.plan`, the plans pass their check, and the positions come from the system's frame
whatever the state order."""

from pathlib import Path

import numpy as np
import pytest

from funnelgen import _funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ["unicycle", "unicycle_y", "point_robot", "steering_car"]


def generator(name):
    return fg.FunnelGenerator.load(str(ROOT / "tests" / "fixtures" / "robots" / f"{name}.json"))


def scene(name, kind):
    return fg.Scene.load(str(ROOT / "examples" / "scenes" / "robots" / f"{name}_{kind}.json"))


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("kind", ["slalom", "forest"])
def test_each_robot_plans_its_scenes_and_the_plan_passes_its_check(name, kind):
    s, g = scene(name, kind), generator(name)
    planner = fg.Planner(s, g)
    assert planner.planner == "rrt" and planner.certified
    p = planner.plan(seed=3)
    assert p.certified and p.stats["planner"] == "rrt"
    report = p.check(trials=30)
    assert report.passed, report.problems
    # The reference positions start at the scene's start position and end in the goal.
    pos = p.positions
    assert pos.shape == (len(p.times), 2)
    assert np.allclose(pos[0], s.start[:2])
    gx0, gy0, gx1, gy1 = s.to_dict()["goal"]["box"]
    assert gx0 <= pos[-1, 0] <= gx1 and gy0 <= pos[-1, 1] <= gy1


def test_positions_follow_the_frame_not_the_state_order():
    # The steering car's states are (px, py, psi, delta, s): the position is the first two; a
    # plan's positions are its states' columns 0 and 1, and the states have five columns.
    p = fg.plan(scene("steering_car", "slalom"), generator("steering_car"), seed=1)
    assert p.states.shape[1] == 5
    assert np.array_equal(p.positions, p.states[:, :2])


def test_a_robot_of_another_system_is_refused_with_the_reason():
    with pytest.raises(fg.FunnelError, match="start"):
        fg.plan(scene("steering_car", "slalom"), generator("unicycle"))


def test_the_frame_is_recognised_and_the_tutorial_runs(tmp_path):
    # docs/ROBOTS.md §5, as written there.
    system = fg.System.load(str(ROOT / "examples" / "robots" / "unicycle.toml"))
    assert system.frame.startswith("position (px, py); heading psi: zero heading points along +x")
    assert system.position_states == [0, 1]
    assert fg.System.load("pendulum").frame is None
    result = fg.synthesize(system)
    assert result.certified
    plan = fg.plan(scene("unicycle", "slalom"), result.generator, seed=1)
    assert plan.stats["planner"] == "rrt"
    assert plan.check(trials=50).passed
    plan.to_mcap(str(tmp_path / "unicycle.mcap"))
    assert (tmp_path / "unicycle.mcap").stat().st_size > 1000
