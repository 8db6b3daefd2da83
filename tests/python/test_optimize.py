"""Trajectory optimisation from Python (``funnelgen.optimize``) and shells
(``FunnelGenerator.with_shell``, ``with_shells_into``): the pendulum's evasive manoeuvre, certified with the shelled
fixtures and not without them, and re-checked on the true pendulum; bad arguments raise
``FunnelError`` naming the problem (docs/GUIDE.md §5)."""

import pickle
from pathlib import Path

import pytest

import funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
FIX = ROOT / "tests" / "fixtures"
SCENE = ROOT / "examples" / "scenes" / "pendulum_evasive.json"


def shelled() -> list[fg.FunnelGenerator]:
    return [fg.FunnelGenerator.load(FIX / f"pendulum_theta0{k}_dwell.json") for k in (5, 9)]


def plain() -> list[fg.FunnelGenerator]:
    return [fg.FunnelGenerator.load(FIX / f"pendulum_theta0{k}.json") for k in (5, 9)]


def test_the_evasive_manoeuvre_is_certified_and_checked() -> None:
    scene = fg.Scene.load(SCENE)
    r = fg.optimize(scene, shelled(), sequence=[0, 1, 0])
    assert r.certified and r.plan is not None
    assert r.sequence == [0, 1, 0] and len(r.switch_steps or []) == 2
    assert r.qp_time is not None and r.qp_time > 0 and r.cost is not None and r.cost > 0
    assert len(r.joints) == 2
    for j in r.joints:
        # Neither whole funnel lies inside the other; the level rule still passes.
        assert j["inclusion_ratio"] > 1.7 and j["passes"]
        assert j["level_after"] == pytest.approx(j["level_before"] * j["inclusion_ratio"] ** 2, rel=1e-9)
    report = r.plan.check(trials=50)
    assert report.passed, report.problems
    assert report.start_level is not None and 0.0 < report.start_level < 1.0
    assert pickle.loads(pickle.dumps(report)).start_level == report.start_level
    # The search over sequences: A must start; A → B and A → B → A are feasible.
    every = fg.optimize(scene, shelled())
    assert [s for s, ok in every.sequences if ok] == [[0, 1], [0, 1, 0]]
    assert every.certified and every.sequence == [0, 1]


def test_without_shells_switching_back_has_no_sound_plan() -> None:
    r = fg.optimize(fg.Scene.load(SCENE), plain(), sequence=[0, 1, 0])
    assert r.plan is None and not r.certified and r.joints == []


def test_with_shell_adds_a_certified_shell() -> None:
    b = plain()[1]
    g = b.with_shell(0.5, {"theta_r": (-0.1, 0.1)})
    shells = g.certificate["shells"]
    assert len(shells) == 1 and shells[0]["check"] == "rigorous" and shells[0]["rate"] > 0
    assert "shells" not in b.certificate  # a copy; the original is unchanged
    with pytest.raises(fg.FunnelError, match="steady offset"):
        b.with_shell(0.2)
    for level, box, why in [
        (1.5, None, r"\(0, 1\)"),
        (0.5, {"q": (0, 1)}, "not a reference variable"),
        (0.5, {"theta_r": (1, 0)}, "theta_r"),
        (0.5, ["theta_r"], "dict"),
        ("x", None, "level"),
    ]:
        with pytest.raises(fg.FunnelError, match=why):
            b.with_shell(level, box)  # type: ignore[arg-type]


def test_with_shells_into_certifies_the_ladder_the_switch_needs() -> None:
    # B's funnel pokes out of A's by rho^2 = 4.708, so switching back needs V/beta <= 0.2124;
    # A's out of B's by 3.251: 0.3076 (the same numbers as `funnel dwell --into`).
    a, b = plain()
    b2 = b.with_shells_into(a, {"theta_r": (-0.1, 0.1)}, rungs=5)
    a2 = a.with_shells_into([b], {"theta_r": (-0.05, 0.05)}, rungs=3)
    for g, n, needs in [(b2, 5, 0.2124), (a2, 3, 0.3076)]:
        shells = g.certificate["shells"]
        levels = [s["level"] for s in shells]
        assert len(shells) == n and all(s["check"] == "rigorous" and s["rate"] > 0 for s in shells)
        assert levels == sorted(levels, reverse=True) and levels[0] == pytest.approx(0.95)
        assert 0.96 * needs < levels[-1] < needs
    r = fg.optimize(fg.Scene.load(SCENE), [a2, b2], sequence=[0, 1, 0])
    assert r.certified and r.plan is not None
    assert "shells" not in b.certificate  # a copy
    bicycle = fg.FunnelGenerator.load(FIX / "bicycle.json")
    for others, rungs, why in [
        (bicycle, 5, "a switch needs the same"),
        ([], 5, "no generator to switch into"),
        (a, 0, "rungs"),
        ("a", 5, "FunnelGenerator"),
        ([a, 3], 5, "FunnelGenerator"),
    ]:
        with pytest.raises(fg.FunnelError, match=why):
            b.with_shells_into(others, rungs=rungs)  # type: ignore[arg-type]


def test_bad_arguments_raise_funnel_error() -> None:
    scene = fg.Scene.load(SCENE)
    with pytest.raises(fg.FunnelError, match="2 generators"):
        fg.optimize(scene, shelled(), sequence=[0, 5])
    with pytest.raises(fg.FunnelError, match="empty"):
        fg.optimize(scene, shelled(), sequence=[])
    with pytest.raises(fg.FunnelError, match="coords"):
        fg.optimize(fg.Scene.load(ROOT / "examples" / "scenes" / "reach_avoid.json"), shelled())
    with pytest.raises(fg.FunnelError, match="dt"):
        fg.optimize(scene, shelled(), dt=-1.0)
    with pytest.raises(fg.FunnelError):
        fg.optimize(scene, shelled(), steps="many")  # type: ignore[arg-type]


def test_a_state_coordinate_plan_is_drawn_in_its_plane(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from funnelgen import plot

    r = fg.optimize(fg.Scene.load(SCENE), shelled(), sequence=[0, 1, 0])
    assert r.plan is not None
    times, centres, shapes = r.plan.sections()
    # One interval per sample, centred at (t, θ_r + c): the time column is plan time.
    assert len(times) == 161 and (centres[:, 0] == times).all()
    assert shapes[:, 0, 0] == pytest.approx((0.025) ** 2)
    ax = plot.plot_plan(r.plan, runs=r.plan.check(trials=5, keep_runs=5))
    assert ax.get_xlabel() == "t" and ax.get_ylabel() == "theta"
    (line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "reference"]
    assert line.get_xdata() == pytest.approx(r.plan.times)
    assert r.plan.svg().count("<ellipse") >= 161
    r.plan.to_mcap(tmp_path / "evasive.mcap")
    assert (tmp_path / "evasive.mcap").stat().st_size > 0
