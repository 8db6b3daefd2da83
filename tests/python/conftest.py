"""Fixtures several test files share: the paper's car (its committed generator), the
reach-avoid scene, and the plan of seed 1 on it (planned once per session, with its tree)."""

from pathlib import Path

import pytest

import funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
BICYCLE = ROOT / "tests" / "fixtures" / "bicycle.json"
REACH_AVOID = ROOT / "examples" / "scenes" / "reach_avoid.json"


@pytest.fixture(scope="session")
def gen():
    """The vehicle's manoeuvring generator, tests/fixtures/bicycle.json."""
    return fg.FunnelGenerator.load(str(BICYCLE))


@pytest.fixture(scope="session")
def scene():
    """The paper's reach-avoid scene, examples/scenes/reach_avoid.json."""
    return fg.Scene.load(str(REACH_AVOID))


@pytest.fixture(scope="session")
def plan1(scene, gen):
    """The plan of seed 1 on the reach-avoid scene, with its tree recorded."""
    return fg.plan(scene, gen, seed=1, record_tree=True)
