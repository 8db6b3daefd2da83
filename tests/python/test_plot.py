"""`funnelgen.plot` (matplotlib, Agg, headless): what each function draws, artist by artist.

Every artist carries a gid naming what it is; the counts and the geometry are checked against
the data they come from (`Plan.sections`, `FunnelGenerator.project`, the regions).
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Ellipse, Polygon, Rectangle  # noqa: E402

import funnelgen as fg  # noqa: E402
from funnelgen import plot  # noqa: E402
from test_synthesis import SCALAR  # noqa: E402  (the scalar system: |u_r| < 1 − δ)

ROOT = Path(__file__).resolve().parents[2]
BICYCLE = ROOT / "tests" / "fixtures" / "bicycle.json"
SCENE = ROOT / "examples" / "scenes" / "reach_avoid.json"


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def patches(ax, gid):
    return [p for p in ax.patches if p.get_gid() == gid]


def lines(ax, gid):
    return [ln for ln in ax.lines if ln.get_gid() == gid]


def ellipses(ax):
    """The Ellipse patches that are not discs (a Circle is an Ellipse too)."""
    return [p for p in ax.patches if isinstance(p, Ellipse) and not isinstance(p, Circle)]


def outline(patch):
    """Points of the patch's outline in data coordinates: the on-curve vertices of its unit
    circle path (the Bézier control points lie off it), through the patch's transform."""
    v = patch.get_path().vertices
    on = v[np.isclose(np.linalg.norm(v, axis=1), 1.0)]
    assert len(on) >= 8
    return patch.get_patch_transform().transform(on)


def assert_is_section(patch, centre, shape):
    """The patch is the ellipse {c + y : yᵀ shape⁻¹ y ≤ 1}: its outline is on the boundary."""
    np.testing.assert_allclose(patch.center, centre, atol=1e-12)
    y = outline(patch) - np.asarray(centre)
    level = np.einsum("ij,jk,ik->i", y, np.linalg.inv(shape), y)
    np.testing.assert_allclose(level, 1.0, rtol=1e-6)


@pytest.fixture(scope="module")
def bicycle(gen):
    # `gen`, `scene` and `plan1` come from conftest.py.
    return gen


@pytest.fixture(scope="module")
def report1(plan1):
    return plan1.check(trials=10, keep_runs=4)


@pytest.fixture(scope="module")
def pendulum():
    return fg.synthesize(fg.System.load("pendulum"))


# --- geometry -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "shape",
    [np.diag([4.0, 1.0]), np.diag([0.25, 9.0]), np.array([[2.0, 0.9], [0.9, 1.0]]), np.array([[1.0, -0.99], [-0.99, 1.0]])],
)
def test_ellipse_patch_is_the_cross_section(shape):
    centre = np.array([0.3, -1.2])
    p = plot.ellipse_patch(centre, shape, gid="x")
    assert isinstance(p, Ellipse) and p.get_gid() == "x"
    assert_is_section(p, centre, shape)
    w = np.linalg.eigvalsh(shape)
    assert sorted([p.width, p.height]) == pytest.approx(sorted(2 * np.sqrt(w)))


def test_ellipse_patch_refuses_wrong_shapes():
    with pytest.raises(ValueError, match=r"\(2,\) centre and a \(2, 2\) shape"):
        plot.ellipse_patch([0, 0, 0], np.eye(2))
    with pytest.raises(ValueError, match=r"\(2, 2\) shape"):
        plot.ellipse_patch([0, 0], np.eye(3))


@pytest.mark.parametrize("count, every", [(10, 1), (10, 3), (10, 9), (10, 10), (10, 20), (1, 5), (0, 2), (353, 4)])
def test_section_indices(count, every):
    idx = plot.section_indices(count, every)
    assert idx == sorted(set(idx))
    if count:
        assert idx[0] == 0 and idx[-1] == count - 1
        assert len(idx) == math.ceil(count / every) + (1 if (count - 1) % every else 0)
    else:
        assert idx == []
    with pytest.raises(ValueError, match="every"):
        plot.section_indices(count, 0)


# --- scenes and plans ------------------------------------------------------------------------


def test_plot_scene_draws_every_obstacle_the_goal_and_the_start(scene):
    ax = plot.plot_scene(scene)
    assert isinstance(ax, Axes)
    obstacles = patches(ax, "obstacle")
    assert len(obstacles) == len(scene.obstacles)
    kinds = {"box": Rectangle, "polygon": Polygon, "disc": Circle}
    for ob, p in zip(scene.obstacles, obstacles):
        (kind,) = set(ob) & set(kinds)
        assert isinstance(p, kinds[kind])
        if kind == "disc":
            np.testing.assert_allclose(p.center, ob["disc"]["center"])
            assert p.radius == ob["disc"]["radius"]
        elif kind == "box":
            x0, y0, x1, y1 = ob["box"]
            assert (p.get_x(), p.get_y(), p.get_width(), p.get_height()) == pytest.approx((x0, y0, x1 - x0, y1 - y0))
        else:
            np.testing.assert_allclose(p.get_xy()[: len(ob["polygon"])], ob["polygon"])
    (goal,) = patches(ax, "goal")
    gx0, gy0, gx1, gy1 = scene.goal["box"]
    assert isinstance(goal, Rectangle) and (goal.get_x(), goal.get_y()) == (gx0, gy0)
    assert len(patches(ax, "workspace")) == 1
    (start,) = lines(ax, "start")
    np.testing.assert_allclose(start.get_xydata()[0], scene.start[:2])
    x0, y0, x1, y1 = scene.workspace
    assert ax.get_xlim() == (x0, x1) and ax.get_ylim() == (y0, y1)
    assert not ellipses(ax)


def test_waypoints_are_marked_and_absent_without_them(scene):
    assert not lines(plot.plot_scene(scene), "waypoint")
    wp = fg.Scene.load(ROOT / "examples/scenes/uturn.json")
    (marks,) = lines(plot.plot_scene(wp), "waypoint")
    np.testing.assert_allclose(marks.get_xydata(), [w[:2] for w in wp.waypoints])


def test_timed_obstacles_and_other_goal_shapes(scene):
    d = scene.to_dict()
    d["obstacles"].append({"disc": {"center": [3.0, -5.0], "radius": 0.4}, "time_window": [1.0, 3.0]})
    d["goal"] = {"disc": {"center": [0.0, 6.0], "radius": 0.9}}
    ax = plot.plot_scene(fg.Scene.from_dict(d), start=False)
    obstacles = patches(ax, "obstacle")
    assert len(obstacles) == len(d["obstacles"])
    assert obstacles[-1].get_hatch() and not obstacles[0].get_hatch()
    assert any("[1, 3]" in t.get_text() for t in ax.texts)
    (goal,) = patches(ax, "goal")
    assert isinstance(goal, Circle) and goal.radius == 0.9
    assert not lines(ax, "start")


@pytest.mark.parametrize("every", [1, 4, 25])
def test_plot_plan_draws_one_ellipse_per_section(plan1, report1, every):
    fig, ax = plt.subplots()
    assert plot.plot_plan(plan1, ax, runs=report1, every=every) is ax
    times, centres, shapes = plan1.sections()
    idx = plot.section_indices(len(times), every)
    funnels = patches(ax, "funnel")
    assert len(funnels) == len(idx) == len(ellipses(ax))
    for k, p in zip(idx, funnels):
        assert_is_section(p, centres[k], shapes[k])
    # The reference, the tree, the runs.
    (ref,) = lines(ax, "reference")
    np.testing.assert_allclose(ref.get_xydata(), plan1.states[:, :2])
    (tree,) = lines(ax, "tree")
    xy = tree.get_xydata()
    assert np.isnan(xy[:, 0]).sum() == len(plan1.tree)
    runs = lines(ax, "run")
    assert len(runs) == len(report1.runs) == 4
    for ln, r in zip(runs, report1.runs):
        np.testing.assert_allclose(ln.get_xydata(), r[:, 1:3])
    # The scene is there too, and the legend.
    assert len(patches(ax, "obstacle")) == len(plan1.scene.obstacles)
    assert ax.get_legend() is not None


def test_plot_plan_options(plan1, report1):
    ax = plot.plot_plan(plan1, tree=False, sections=False, legend=False)
    assert not patches(ax, "funnel") and not lines(ax, "tree") and not lines(ax, "run")
    assert len(lines(ax, "reference")) == 1 and ax.get_legend() is None
    # Runs as plain arrays, [t, x, y] or [x, y] rows.
    runs = [report1.runs[0], report1.runs[1][:, 1:3]]
    ax = plot.plot_plan(plan1, runs=runs, every=1000)
    assert len(lines(ax, "run")) == 2 and len(patches(ax, "funnel")) == 2
    with pytest.raises(ValueError, match=r"runs\[0\] must be a \(T, 3\) array"):
        plot.plot_plan(plan1, runs=[np.zeros((3, 4))])
    with pytest.raises(ValueError, match="every"):
        plot.plot_plan(plan1, every=0)


def test_a_plan_without_its_tree_draws_none(scene, bicycle):
    p = fg.plan(scene, bicycle, seed=2)
    assert p.tree == []
    ax = plot.plot_plan(p, every=10)
    assert not lines(ax, "tree") and len(patches(ax, "funnel")) == len(plot.section_indices(len(p.times), 10))


# --- generators and regions ---------------------------------------------------------------------


def test_plot_funnel_pendulum_sweeps_theta_r_over_the_region(pendulum):
    g = pendulum.generator
    ax = plot.plot_funnel(g, n=5)
    funnels = patches(ax, "funnel")
    assert len(funnels) == len(ellipses(ax)) == 5
    lo, hi = g.region["theta_r"]
    for theta, p in zip(np.linspace(lo, hi, 5), funnels):
        centre, shape = g.project([theta, 0.0], [0, 1])
        assert_is_section(p, centre, shape)
        assert p.get_label() == f"theta_r = {theta:.3g}"
    (box,) = patches(ax, "tracking")
    assert isinstance(box, Rectangle)
    assert (box.get_x(), box.get_width()) == pytest.approx((-0.2, 0.4))
    assert ax.get_xlabel() == "e_theta" and ax.get_ylabel() == "e_omega"
    # omega_r instead, and given reference states.
    ax = plot.plot_funnel(g, n=3, vary="omega_r", tracking=False)
    assert [p.get_label() for p in patches(ax, "funnel")] == ["omega_r = -1", "omega_r = 0", "omega_r = 1"]
    assert not patches(ax, "tracking")
    xr = np.array([[0.1, 0.2], [-0.3, 0.0], [0.0, 0.5]])
    fig, ax2 = plt.subplots()
    assert plot.plot_funnel(g, xr, coords=(1, 0), ax=ax2) is ax2
    for row, p in zip(xr, patches(ax2, "funnel")):
        assert_is_section(p, *g.project(row, [1, 0]))
    assert ax2.get_xlabel() == "e_omega"
    assert len(patches(plot.plot_funnel(g, xr[0]), "funnel")) == 1


def test_plot_funnel_on_the_vehicle_and_bad_arguments(bicycle):
    ax = plot.plot_funnel(bicycle, coords=(0, 1), n=4)
    funnels = patches(ax, "funnel")
    assert len(funnels) == 4 and funnels[0].get_label().startswith("v_r = ")
    # v_r sweeps its region; the unrestricted x_r, y_r, theta_r sit at 0.
    lo, hi = bicycle.region["v_r"]
    for v, p in zip(np.linspace(lo, hi, 4), funnels):
        assert_is_section(p, *bicycle.project([0.0, 0.0, 0.0, v], [0, 1]))
    with pytest.raises(ValueError, match="coords must be two indices"):
        plot.plot_funnel(bicycle, coords=(0, 7))
    with pytest.raises(ValueError, match="coords must be two indices"):
        plot.plot_funnel(bicycle, coords=(0,))
    with pytest.raises(ValueError, match=r"x_r must be \(4,\) or \(N, 4\)"):
        plot.plot_funnel(bicycle, x_r=[0.0, 1.0])
    with pytest.raises(ValueError, match="vary must be a reference state"):
        plot.plot_funnel(bicycle, vary="u_r1")
    with pytest.raises(ValueError, match="not restricted"):
        plot.plot_funnel(bicycle, vary="theta_r")


def test_plot_region_bars_against_region_max(pendulum):
    ax = plot.plot_region(pendulum)
    certified = patches(ax, "region")
    allowed = patches(ax, "region_max")
    names = [t.get_text() for t in ax.get_yticklabels()]
    assert names == ["theta_r", "omega_r", "u_r"]
    assert len(certified) == len(allowed) == 3
    assert all(isinstance(p, Rectangle) for p in certified + allowed)
    # Bars from the certified region; region_max from the spec's [synthesis] table.
    spec_max = {"theta_r": (-0.5, 0.5), "omega_r": (-1, 1), "u_r": (-1, 1)}
    for name, c, a in zip(names, certified, allowed):
        lo, hi = pendulum.region[name]
        assert (c.get_x(), c.get_width()) == pytest.approx((lo, hi - lo))
        assert (a.get_x(), a.get_width()) == pytest.approx((spec_max[name][0], spec_max[name][1] - spec_max[name][0]))
    assert certified[2].get_width() < allowed[2].get_width()
    # The generator draws the same; region_max={} draws none; a given one replaces the spec's.
    ax = plot.plot_region(pendulum.generator, region_max={})
    assert len(patches(ax, "region")) == 3 and not patches(ax, "region_max")
    ax = plot.plot_region(pendulum.generator, region_max={"u_r": (-2, 2)})
    (a,) = patches(ax, "region_max")
    assert (a.get_x(), a.get_width()) == (-2, 4)


def test_plot_region_in_a_plane_and_without_certificate(pendulum):
    ax = plot.plot_region(pendulum, pair=("theta_r", "u_r"))
    (c,) = patches(ax, "region")
    (a,) = patches(ax, "region_max")
    lo, hi = pendulum.region["theta_r"]
    ulo, uhi = pendulum.region["u_r"]
    assert (c.get_x(), c.get_y(), c.get_width(), c.get_height()) == pytest.approx((lo, ulo, hi - lo, uhi - ulo))
    assert (a.get_x(), a.get_y(), a.get_width(), a.get_height()) == pytest.approx((-0.5, -1, 1, 2))
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("theta_r", "u_r")
    with pytest.raises(ValueError, match="not a region variable"):
        plot.plot_region(pendulum, pair=("theta_r", "nope"))
    none = fg.synthesize(fg.System.from_toml(SCALAR.format(delta=1.2)))
    assert not none.certified
    ax = plot.plot_region(none, region_max={"x_r": (-5, 5), "u_r": (-1, 1)})
    assert not patches(ax, "region") and len(patches(ax, "region_max")) == 2
    assert "no certificate" in ax.get_title()
    # A plain region dict.
    ax = plot.plot_region({"a": (0, 1), "b": (-1, 1)}, region_max={"a": (-1, 2)})
    assert len(patches(ax, "region")) == 2 and len(patches(ax, "region_max")) == 1


def test_plot_library(pendulum):
    deltas = [0.1, 0.3, 0.5, 1.2]
    results = [fg.synthesize(fg.System.from_toml(SCALAR.format(delta=d))) for d in deltas]
    ax = plot.plot_library(results, x=deltas, y="u_r", xlabel="disturbance bound")
    (line,) = lines(ax, "library")
    np.testing.assert_allclose(line.get_xdata(), deltas[:3])
    np.testing.assert_allclose(line.get_ydata(), [r.region["u_r"][1] for r in results[:3]])
    (bad,) = lines(ax, "uncertified")
    assert list(bad.get_xdata()) == [1.2] and list(bad.get_ydata()) == [0.0]
    assert ax.get_xlabel() == "disturbance bound" and ax.get_ylabel() == "u_r bound"
    # Functions of a result for both axes.
    ax = plot.plot_library(results[:3], x=lambda r: r.p_certified, y=lambda r: r.seconds)
    (line,) = lines(ax, "library")
    assert len(line.get_xdata()) == 3 and not lines(ax, "uncertified")
    with pytest.raises(ValueError, match="x has 2 values for 4 results"):
        plot.plot_library(results, x=[1, 2], y="u_r")


def test_figures_save(plan1, report1, pendulum, tmp_path):
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    plot.plot_plan(plan1, axes[0], runs=report1, every=5)
    plot.plot_funnel(pendulum.generator, ax=axes[1])
    plot.plot_region(pendulum, ax=axes[2])
    out = tmp_path / "all.png"
    fig.savefig(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_lines_are_lines(plan1):
    ax = plot.plot_plan(plan1)
    assert all(isinstance(ln, Line2D) for ln in ax.lines)


# --- the optional dependency -------------------------------------------------------------------


def test_importing_the_module_does_not_import_matplotlib():
    code = "import sys, funnelgen.plot; assert 'matplotlib' not in sys.modules, sorted(sys.modules)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_without_matplotlib_the_error_says_what_to_install(monkeypatch, scene):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(ImportError, match=r"pip install funnelgen\[plot\]"):
        plot.plot_scene(scene)
    with pytest.raises(ImportError, match=r"pip install funnelgen\[plot\]"):
        plot.ellipse_patch([0, 0], np.eye(2))


def test_every_public_function_is_documented():
    for name in plot.__all__:
        doc = getattr(plot, name).__doc__ or ""
        assert "Returns" in doc, name
