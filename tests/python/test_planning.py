"""Planning from Python: `Scene`, `plan`, `plan_many`, `Plan`, `Plan.check`, the exports.

The plans come from the certified vehicle generator `tests/fixtures/bicycle.json` in the scene
`examples/scenes/reach_avoid.json`. The comparisons with the `funnel` command use the binary
`tests/python/funnel_binary.py` finds (`$FUNNEL_BIN`, else the newest build under `target/`) and
are skipped without one.
"""

import json
import os
import pickle
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import funnelgen
from funnel_binary import funnel_binary

# The compiled core's planning API (re-exported by the package as `funnelgen.plan`, …).
from funnelgen import _funnelgen as fg

ROOT = Path(__file__).resolve().parents[2]
GENERATOR = ROOT / "tests" / "fixtures" / "bicycle.json"
OTHER_SYSTEM = ROOT / "tests" / "fixtures" / "double_integrator_lqr.json"
SCENE = ROOT / "examples" / "scenes" / "reach_avoid.json"


def walled(scene):
    """The scene with a wall across the whole workspace between the start and the goal."""
    d = scene.to_dict()
    xmin, _, xmax, _ = d["workspace"]
    d["obstacles"].append({"box": [xmin, 3.9, xmax, 4.1]})
    return fg.Scene.from_dict(d)


def without_timing(plan_json):
    d = json.loads(plan_json)
    d["stats"].pop("planning_ms")
    return d


def picklable():
    """Pickle finds the classes as `funnelgen.<name>` (their `__module__`)."""
    missing = [n for n in ("Scene", "Plan", "PlanOutcome", "CheckReport") if not hasattr(funnelgen, n)]
    assert not missing, f"funnelgen/__init__.py must re-export {missing} for pickling"


def run_funnel(*args):
    exe = funnel_binary()
    if exe is None:
        pytest.skip("no built `funnel` binary (set FUNNEL_BIN or build target/release/funnel, tests/python/funnel_binary.py)")
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=ROOT, timeout=600)


# `gen`, `scene` and `plan1` come from conftest.py.


@pytest.fixture(scope="module")
def report1(plan1):
    return plan1.check(trials=20, keep_runs=5)


# --- the scene ------------------------------------------------------------------------------


def test_scene_properties_and_round_trips(scene, tmp_path):
    raw = json.loads(SCENE.read_text())
    np.testing.assert_array_equal(scene.workspace, raw["workspace"])
    assert scene.workspace.shape == (4,) and scene.workspace.dtype == np.float64
    np.testing.assert_array_equal(scene.start, raw["start"])
    assert scene.goal == raw["goal"]
    assert scene.obstacles == raw["obstacles"]
    assert scene.to_dict() == raw
    assert fg.Scene.from_json(scene.to_json()).to_dict() == raw
    # from_dict takes numpy arrays and scalars as numbers.
    d = scene.to_dict()
    d["start"] = np.array(d["start"])
    d["workspace"] = [np.float64(v) for v in d["workspace"]]
    assert fg.Scene.from_dict(d).to_dict() == raw
    # save is atomic and takes a str or a Path; load takes both too.
    out = tmp_path / "scene.json"
    scene.save(out)
    assert fg.Scene.load(out).to_dict() == raw
    assert fg.Scene.load(str(out)).to_dict() == raw
    with pytest.raises(fg.FunnelError):
        scene.save(tmp_path)  # a folder: refused, nothing written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]
    picklable()
    assert pickle.loads(pickle.dumps(scene)).to_dict() == raw


@pytest.mark.parametrize(
    "edit, why",
    [
        (lambda d: d.update(start=[-3.0, -3.0, 0, 1]), "inside obstacle 0"),
        (lambda d: d.update(start=[9.0, 0, 0, 1]), "outside the workspace"),
        (lambda d: d.update(begin=d.pop("start")), "unknown field"),
        (lambda d: d["obstacles"].append({"box": [1, 0, -1, 2]}), "obstacle 6"),
        (lambda d: d["obstacles"].append({"polygon": [[0, 0], [0, 1], [1, 0]]}), "convex"),
        (lambda d: d["obstacles"].append({"disc": {"center": [0, 0], "radius": -1}}), "radius"),
        (lambda d: d.update(start=[0, float("nan"), 0, 1]), "Scene.from_dict"),
    ],
)
def test_malformed_scenes_are_refused_with_the_reason(scene, edit, why):
    d = scene.to_dict()
    edit(d)
    with pytest.raises(fg.FunnelError, match=why):
        fg.Scene.from_dict(d)


def test_scene_errors_are_typed_with_the_parts_they_name(scene, tmp_path):
    d = scene.to_dict()
    d["start"] = [-3.0, -3.0, 0, 1]
    with pytest.raises(fg.InvalidScene, match="inside obstacle 0") as e:
        fg.Scene.from_dict(d)
    assert isinstance(e.value, fg.FunnelError)
    assert (e.value.kind, e.value.obstacle, e.value.waypoint) == ("start_blocked", 0, None)
    assert e.value.position == [-3.0, -3.0]
    d = scene.to_dict()
    d["start"] = [9.0, 0, 0, 1]
    with pytest.raises(fg.InvalidScene) as e:
        fg.Scene.from_dict(d)
    assert (e.value.kind, e.value.obstacle) == ("start_blocked", None)
    d = scene.to_dict()
    d["obstacles"].append({"box": [1, 0, -1, 2]})
    with pytest.raises(fg.InvalidScene, match="obstacle 6: box") as e:
        fg.Scene.from_dict(d)
    assert (e.value.kind, e.value.obstacle) == ("shape", 6)
    with pytest.raises(fg.InvalidScene) as e:
        fg.Scene.from_json("{")
    assert e.value.kind == "parse"
    # A scene file: the message names the file, the kind is the scene's.
    bad = tmp_path / "bad.json"
    d = scene.to_dict()
    d["obstacles"][0]["time_window"] = [2.0, 1.0]
    bad.write_text(json.dumps(d))
    with pytest.raises(fg.InvalidScene, match="bad.json: invalid scene: obstacle 0: time window") as e:
        fg.Scene.load(bad)
    assert (e.value.kind, e.value.obstacle) == ("time_window", 0)


def test_plan_errors_are_typed_with_the_parts_they_name(plan1, tmp_path):
    d = json.loads(plan1.to_json())
    d["format"] = "funnelgen.plan/0"
    with pytest.raises(fg.InvalidPlan, match="file has format `funnelgen.plan/0`") as e:
        fg.Plan.from_json(json.dumps(d))
    assert isinstance(e.value, fg.FunnelError)
    assert (e.value.kind, e.value.segment, e.value.generator, e.value.path) == ("format", None, None, None)
    d = json.loads(plan1.to_json())
    d["segments"][-1]["dt"] = -1.0
    with pytest.raises(fg.InvalidPlan, match="must be positive") as e:
        fg.Plan.from_json(json.dumps(d))
    assert (e.value.kind, e.value.segment) == ("inconsistent", len(d["segments"]) - 1)
    # In a file: the path is named, the kind is the text's.
    f = tmp_path / "plan.json"
    f.write_text("not json")
    with pytest.raises(fg.InvalidPlan, match="plan.json: not valid JSON") as e:
        fg.Plan.load(f)
    assert e.value.kind == "parse" and e.value.path == str(f)
    with pytest.raises(fg.InvalidPlan) as e:
        fg.Plan.load(tmp_path / "missing.json")
    assert e.value.kind == "io" and e.value.path.endswith("missing.json")
    # A plan whose scene is broken raises the scene's error.
    d = json.loads(plan1.to_json())
    d["scene"]["start"] = [float(v) for v in d["scene"]["start"]]
    d["scene"]["obstacles"].append({"disc": {"center": [0, 0], "radius": -1}})
    with pytest.raises(fg.InvalidScene, match="radius") as e:
        fg.Plan.from_json(json.dumps(d))
    assert e.value.kind == "shape"
    d = json.loads(plan1.to_json())
    d["system"] = "pendulum"
    with pytest.raises(fg.InvalidPlan, match="`system` is `pendulum`, but generator 0 is for the system") as e:
        fg.Plan.from_json(json.dumps(d))
    assert e.value.kind == "metadata"
    with pytest.raises(fg.InvalidPlan, match="MAX_TOTAL_STEPS") as e:
        plan1.check(trials=10**12)
    assert e.value.kind == "too_much_work"


# --- planning and the plan's data ---------------------------------------------------------------


def test_plan_is_found_certified_and_passes_its_check(plan1, report1):
    assert isinstance(plan1, fg.Plan)
    assert plan1.system == "bicycle" and plan1.certified
    assert plan1.duration > 0
    assert [g.name for g in plan1.generators] == [fg.FunnelGenerator.load(str(GENERATOR)).name]
    assert plan1.scene.to_dict() == json.loads(SCENE.read_text())
    stats = plan1.stats
    assert stats["seed"] == 1 and stats["planner"] == "rrt" and stats["nodes"] >= 2
    assert stats["duration_before_shortcut"] >= plan1.duration - 1e-9
    assert isinstance(report1, fg.CheckReport)
    assert report1.passed, report1.problems
    assert report1.problems == [] and report1.trials == 20
    assert (report1.funnel_escapes, report1.collisions, report1.goal_misses) == (0, 0, 0)
    assert report1.reference_error < 1e-6 and report1.scene_samples > 0
    assert 0 < report1.max_level <= 1 + 1e-9
    assert len(report1.runs) == 5
    for r in report1.runs:
        assert r.ndim == 2 and r.shape[1] == 3 and np.all(np.diff(r[:, 0]) > 0)


def test_reference_arrays_are_consistent(plan1, scene):
    t, x, u, seg = plan1.times, plan1.states, plan1.inputs, plan1.segment_of_sample
    n = len(t)
    assert t.shape == (n,) and x.shape == (n, 4) and u.shape == (n, 2) and seg.shape == (n,)
    assert t.dtype == x.dtype == u.dtype == np.float64 and seg.dtype == np.int64
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(plan1.duration, abs=1e-9)
    np.testing.assert_allclose(x[0], scene.start, atol=1e-9)
    segments = plan1.segments
    assert set(segments[0]) == {"generator", "generator_name", "t_start", "t_end", "dt", "steps"}
    # Segments join in time; each owns its samples but its end, which starts the next one.
    assert np.all(np.diff(seg) >= 0) and seg[0] == 0 and seg[-1] == len(segments) - 1
    counts = np.bincount(seg, minlength=len(segments))
    expected = [s["steps"] for s in segments]
    expected[-1] += 1
    np.testing.assert_array_equal(counts, expected)
    for k, s in enumerate(segments):
        assert s["generator"] == 0 and s["generator_name"] == plan1.generators[0].name
        ts = t[seg == k]
        assert ts[0] == pytest.approx(s["t_start"], abs=1e-12)
        np.testing.assert_allclose(np.diff(ts), s["dt"], rtol=1e-9)
        assert s["t_end"] == pytest.approx(s["t_start"] + s["steps"] * s["dt"], abs=1e-12)
        if k:
            assert s["t_start"] == pytest.approx(segments[k - 1]["t_end"], abs=1e-9)
        # The inputs are held over each segment.
        assert np.all(u[seg == k] == u[seg == k][0])
    # The reference stays in the generator's region.
    region = plan1.generators[0].region
    lo, hi = region["v_r"]
    assert np.all((x[:, 3] >= lo - 1e-9) & (x[:, 3] <= hi + 1e-9))
    lo, hi = region["u_r2"]
    assert np.all((u[:, 1] >= lo - 1e-9) & (u[:, 1] <= hi + 1e-9))


def test_sections_follow_the_reference(plan1):
    times, centres, shapes = plan1.sections()
    k = len(plan1.times)
    assert times.shape == (k,) and centres.shape == (k, 2) and shapes.shape == (k, 2, 2)
    np.testing.assert_allclose(times, plan1.times)
    # Each cross-section is an ellipse near its reference position.
    np.testing.assert_allclose(shapes, np.transpose(shapes, (0, 2, 1)))
    assert np.all(np.linalg.eigvalsh(shapes) > 0)
    reach = np.sqrt(np.linalg.eigvalsh(shapes).max(axis=1))
    offset = np.linalg.norm(centres - plan1.states[:, :2], axis=1)
    assert np.all(offset <= reach + 1e-9)
    # The last funnel lies in the goal box.
    (x0, y0, x1, y1) = plan1.scene.goal["box"]
    half = np.sqrt(np.diag(shapes[-1]))
    assert x0 <= centres[-1, 0] - half[0] and centres[-1, 0] + half[0] <= x1
    assert y0 <= centres[-1, 1] - half[1] and centres[-1, 1] + half[1] <= y1


def test_tree_is_kept_only_when_recorded(plan1, scene, gen):
    assert len(plan1.tree) >= 1
    for edge in plan1.tree:
        assert edge.ndim == 2 and edge.shape[1] == 2 and len(edge) >= 2
    assert fg.plan(scene, gen, seed=1).tree == []
    assert fg.Plan.from_json(plan1.to_json()).tree == []


def test_save_load_and_pickle_round_trip(plan1, report1, tmp_path):
    out = tmp_path / "plan.json"
    plan1.save(str(out))
    back = fg.Plan.load(str(out))
    assert back.to_json() == plan1.to_json() == out.read_text()
    assert json.loads(out.read_text())["format"] == "funnelgen.plan/1"
    for name in ("times", "states", "inputs", "segment_of_sample"):
        np.testing.assert_array_equal(getattr(back, name), getattr(plan1, name))
    assert back.segments == plan1.segments and back.stats == plan1.stats
    assert fg.Plan.load(out).duration == plan1.duration  # a pathlib.Path too
    # Pickling keeps everything, the tree included.
    picklable()
    p = pickle.loads(pickle.dumps(plan1))
    assert p.to_json() == plan1.to_json() and len(p.tree) == len(plan1.tree)
    r = pickle.loads(pickle.dumps(report1))
    assert (r.passed, r.problems, r.trials, r.max_level, r.seconds) == (
        report1.passed, report1.problems, report1.trials, report1.max_level, report1.seconds)
    assert all(np.array_equal(a, b) for a, b in zip(r.runs, report1.runs)) and len(r.runs) == len(report1.runs)
    # save is atomic: a failed write leaves the existing file as it was.
    with pytest.raises(fg.FunnelError):
        plan1.save(str(tmp_path))
    assert out.read_text() == plan1.to_json()


def test_plan_many_matches_plan_seed_by_seed(scene, gen):
    outcomes = fg.plan_many(scene, gen, range(1, 6))
    assert [o.stats["seed"] for o in outcomes] == [1, 2, 3, 4, 5]
    for seed, o in zip(range(1, 6), outcomes):
        assert isinstance(o, fg.PlanOutcome) and o.success and o.failure is None
        one = fg.plan(scene, gen, seed=seed)
        assert o.plan.duration == one.duration
        assert without_timing(o.plan.to_json()) == without_timing(one.to_json())
        assert o.plan.tree == []
    picklable()
    back = pickle.loads(pickle.dumps(outcomes))
    assert [o.plan.duration for o in back] == [o.plan.duration for o in outcomes]
    assert [o.stats for o in back] == [o.stats for o in outcomes]
    assert fg.plan_many(scene, gen, []) == []


def test_options_reach_the_planner(scene, gen):
    base = fg.plan(scene, gen, seed=2)
    assert without_timing(fg.plan(scene, gen, seed=2, time_limit=None).to_json()) == without_timing(base.to_json())
    raw = fg.plan(scene, gen, seed=2, shortcut=False)
    assert raw.duration == pytest.approx(base.stats["duration_before_shortcut"])
    assert raw.duration >= base.duration
    slow = fg.plan(scene, gen, seed=2, cruise_speed=1.0, max_edge_length=np.float64(1.5), max_iterations=np.int64(100000))
    assert slow.states[:, 3].max() <= 1.0 + 1e-9
    assert slow.check(trials=0).passed


def test_the_same_plan_as_the_funnel_command(scene, gen, tmp_path):
    out = tmp_path / "cli.json"
    run = run_funnel("plan", SCENE, "-g", GENERATOR, "--seed", 3, "-o", out, "--json")
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    p = fg.plan(scene, gen, seed=3)
    assert summary["duration_s"] == p.duration and summary["segments"] == len(p.segments)
    assert without_timing(out.read_text()) == without_timing(p.to_json())


def test_check_is_funnel_check_plan(plan1, tmp_path):
    out = tmp_path / "plan.json"
    plan1.save(out)
    run = run_funnel("check-plan", out, "--trials", 20, "--seed", 4, "--json")
    assert run.returncode == 0, run.stderr
    cli = json.loads(run.stdout)
    r = plan1.check(trials=20, seed=4)
    for key in ("passed", "problems", "reference_error", "scene_samples", "trials", "funnel_escapes",
                "collisions", "goal_misses", "max_level"):
        assert getattr(r, key) == cli[key], key


def test_a_tampered_plan_fails_its_check_or_its_load(plan1, tmp_path):
    d = json.loads(plan1.to_json())
    # A state inside a segment moved into obstacle 0 (the box [-5, -3.3, 1, -2.7]): the file
    # still reads, its check finds the reference broken and the funnel in the obstacle.
    k = max(range(len(d["segments"])), key=lambda i: len(d["segments"][i]["states"]))
    states = d["segments"][k]["states"]
    assert len(states) >= 3
    states[len(states) // 2][:2] = [-2.0, -3.0]
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(d))
    tampered = fg.Plan.load(bad)
    r = tampered.check(trials=0)
    assert not r.passed and r.reference_error > 1e-6
    assert len(r.problems) == 1 and f"segment {k}, step {len(states) // 2 - 1}" in r.problems[0], r.problems
    assert "is not the reference model's solution under the stored inputs" in r.problems[0]
    # An obstacle added to the embedded scene on the reference (away from the start): the
    # reference is intact, the funnel meets the new obstacle.
    d = json.loads(plan1.to_json())
    i = len(plan1.times) // 2
    x, y = plan1.states[i, :2]
    d["scene"]["obstacles"].append({"disc": {"center": [x, y], "radius": 0.05}})
    blocked = fg.Plan.from_json(json.dumps(d))
    r = blocked.check(trials=5)
    n_obstacles = len(plan1.scene.obstacles)
    assert not r.passed and r.reference_error < 1e-6
    assert len(r.problems) == 1 and f"meets obstacle {n_obstacles}" in r.problems[0], r.problems
    assert r.collisions > 0, "the true system drives through the new obstacle"
    # A joint broken: refused when read, naming the segment.
    d = json.loads(plan1.to_json())
    if len(d["segments"]) > 1:
        d["segments"][1]["states"][0][0] += 0.5
        with pytest.raises(fg.FunnelError, match="segment 1 starts at"):
            fg.Plan.from_json(json.dumps(d))
    # A duration that does not match the segments, and another format.
    d = json.loads(plan1.to_json())
    d["duration"] += 1
    with pytest.raises(fg.FunnelError, match="duration"):
        fg.Plan.from_json(json.dumps(d))
    d["format"] = "funnelgen.plan/0"
    with pytest.raises(fg.FunnelError, match="format"):
        fg.Plan.from_json(json.dumps(d))


def test_no_plan_found_on_a_walled_scene(scene, gen):
    blocked = walled(scene)
    with pytest.raises(fg.NoPlanFound, match=r"seed 7: no plan within 300 samples \(300 samples drawn") as e:
        fg.plan(blocked, gen, seed=7, max_iterations=300)
    assert isinstance(e.value, fg.FunnelError) and isinstance(e.value, ValueError)
    outcomes = fg.plan_many(blocked, gen, [1, 2], max_iterations=300)
    assert [o.success for o in outcomes] == [False, False]
    assert all(o.plan is None and o.failure == "no plan within 300 samples" for o in outcomes)
    assert [o.stats["iterations"] for o in outcomes] == [300, 300]


def test_uncertified_generators_need_allow_uncertified(scene, gen):
    d = json.loads(gen.to_json())
    d["certificate"]["monte_carlo"]["funnel_escapes"] = 3
    # Edited, the file no longer matches its seal and is refused, the field named; without the
    # seal it reads, and is not certified (its record has escapes, and it is unsealed).
    with pytest.raises(fg.FunnelError, match="certificate.monte_carlo"):
        fg.FunnelGenerator.from_json(json.dumps(d))
    d["certificate"]["digests"] = {}
    bad = fg.FunnelGenerator.from_json(json.dumps(d))
    assert not bad.certified
    with pytest.raises(fg.FunnelError, match="not certified.*allow_uncertified=True"):
        fg.plan(scene, bad)
    p = fg.plan(scene, [bad], allow_uncertified=True, seed=1)
    assert not p.certified
    # Mixed with the certified one: plans, but the plan is not certified.
    mixed = fg.plan(scene, [gen, bad], allow_uncertified=True)
    assert not mixed.certified and len(mixed.generators) == 2
    assert {s["generator_name"] for s in mixed.segments} <= {gen.name, bad.name}


def test_a_generator_of_another_system_is_refused(scene, gen):
    other = fg.FunnelGenerator.load(str(OTHER_SYSTEM))
    with pytest.raises(fg.FunnelError, match="generator 1 .*system `double_integrator`.*`bicycle`"):
        fg.plan(scene, [gen, other], allow_uncertified=True)
    with pytest.raises(fg.FunnelError, match="start"):
        fg.plan(scene, other, allow_uncertified=True)
    with pytest.raises(fg.FunnelError, match="system"):
        fg.plan_many(scene, (gen, other), [1], allow_uncertified=True)


def bad_calls(scene, gen, plan1):
    """(call, expected message) pairs: each call must raise a FunnelError matching it."""
    return [
        (lambda: fg.plan(None, gen), "scene is None"),
        (lambda: fg.plan(scene.to_dict(), gen), "must be a funnelgen.Scene"),
        (lambda: fg.plan(str(SCENE), gen), "must be a funnelgen.Scene"),
        (lambda: fg.plan(scene, None), "generators is None"),
        (lambda: fg.plan(scene, []), "generators is empty"),
        (lambda: fg.plan(scene, [gen, "x"]), r"generators\[1\] must be a FunnelGenerator, got str"),
        (lambda: fg.plan(scene, str(GENERATOR)), "FunnelGenerator.load"),
        (lambda: fg.plan(scene, 3), "generators must be"),
        (lambda: fg.plan(scene, gen, bogus=1), "unknown option `bogus`.*max_iterations.*switch_bias"),
        (lambda: fg.plan(scene, gen, goal_bias=2.0), "goal_bias.*probability"),
        (lambda: fg.plan(scene, gen, switch_bias=-0.1), "switch_bias"),
        (lambda: fg.plan(scene, gen, max_iterations=0), "max_iterations.*at least 1"),
        (lambda: fg.plan(scene, gen, max_iterations=-3), "max_iterations.*≥ 0"),
        (lambda: fg.plan(scene, gen, time_limit=0), "time_limit.*positive"),
        (lambda: fg.plan(scene, gen, time_limit=float("inf")), "time_limit.*finite"),
        (lambda: fg.plan(scene, gen, sample_spacing=float("nan")), "sample_spacing"),
        (lambda: fg.plan(scene, gen, cruise_speed=-1), "cruise_speed"),
        (lambda: fg.plan(scene, gen, time_limit="fast"), "time_limit.*must be a number, got str"),
        (lambda: fg.plan(scene, gen, shortcut=1), "shortcut.*True or False"),
        (lambda: fg.plan(scene, gen, seed=1.5), "seed.*integer"),
        (lambda: fg.plan(scene, gen, seed=-1), "seed.*≥ 0"),
        (lambda: fg.plan(scene, gen, seed=True), "seed.*integer"),
        (lambda: fg.plan_many(scene, gen, [1], seed=3), "unknown option `seed`.*third argument"),
        (lambda: fg.plan_many(scene, gen, [1], record_tree=True), "unknown option `record_tree`"),
        (lambda: fg.plan_many(scene, gen, None), "seeds is None"),
        (lambda: fg.plan_many(scene, gen, 5), "seeds must be an iterable"),
        (lambda: fg.plan_many(scene, gen, [1, -2]), r"seeds\[1\]"),
        (lambda: fg.plan_many(scene, gen, [1], goal_bias=3), "goal_bias"),
        (lambda: fg.Scene.load("no/such/scene.json"), "cannot read the scene file"),
        (lambda: fg.Scene.load(None), "path is None"),
        (lambda: fg.Scene.load(42), "must be a path"),
        (lambda: fg.Scene.from_json("{"), "invalid scene"),
        (lambda: fg.Scene.from_json(None), "JSON text"),
        (lambda: fg.Scene.from_dict(None), "None"),
        (lambda: fg.Scene.from_dict([1, 2]), "needs a dict, got list"),
        (lambda: fg.Scene.from_dict({"workspace": [0, 0, 1, 1]}), "invalid scene: missing field"),
        (lambda: fg.Plan.load("no/such/plan.json"), "no/such/plan.json"),
        (lambda: fg.Plan.from_json("{}"), "format"),
        (lambda: fg.Plan.from_json("not json"), "not valid JSON"),
        (lambda: plan1.to_svg(None), "path is None"),
        (lambda: plan1.to_svg("x.svg", runs="runs"), "runs must be a CheckReport"),
        (lambda: plan1.svg(runs=plan1), "runs must be a CheckReport.*got Plan"),
        (lambda: plan1.to_mcap("no/such/folder/x.mcap" if os.name == "nt" else "/proc/no/x.mcap"), "x.mcap"),
        (lambda: plan1.check(trials=-1), "trials.*≥ 0"),
        (lambda: plan1.check(seed="one"), "seed.*integer"),
        (lambda: plan1.check(trials=10**12), "MAX_TOTAL_STEPS"),
    ]


def test_bad_inputs_are_funnel_errors_with_clear_messages(scene, gen, plan1):
    for call, why in bad_calls(scene, gen, plan1):
        with pytest.raises(fg.FunnelError, match=why):
            call()


def test_svg_and_mcap_exports(plan1, report1, tmp_path):
    svg = plan1.svg()
    assert svg.lstrip().startswith(("<svg", "<?xml")) and svg.rstrip().endswith("</svg>")
    with_runs = plan1.svg(runs=report1)
    assert len(with_runs) > len(svg)
    out = tmp_path / "plan.svg"
    plan1.to_svg(str(out), runs=report1)
    assert out.read_text() == with_runs
    plan1.to_svg(tmp_path / "plain.svg")
    assert (tmp_path / "plain.svg").read_text() == svg
    m = tmp_path / "plan.mcap"
    plan1.to_mcap(str(m), runs=report1)
    assert m.read_bytes()[:8] == b"\x89MCAP0\r\n"
    plan1.to_mcap(tmp_path / "plain.mcap")
    mcap_reader = pytest.importorskip("mcap.reader")
    with open(m, "rb") as f:
        summary = mcap_reader.make_reader(f).get_summary()
    topics = {c.id: c.topic for c in summary.channels.values()}
    counts = {topics[i]: n for i, n in summary.statistics.channel_message_counts.items()}
    assert counts["/plan/funnel"] == len(plan1.sections()[0])
    assert counts["/plan/stats"] == 1 and counts["/plan/runs"] == 1 and counts["/plan/reference"] == 1
    with open(tmp_path / "plain.mcap", "rb") as f:
        plain = mcap_reader.make_reader(f).get_summary()
    assert "/plan/runs" not in {c.topic for c in plain.channels.values()}


CHILD = """
import os, signal, threading, time
from funnelgen import _funnelgen as fg
scene = fg.Scene.load({scene!r})
d = scene.to_dict()
d["obstacles"].append({{"box": [-5, 3.9, 5, 4.1]}})
blocked = fg.Scene.from_dict(d)
gen = fg.FunnelGenerator.load({gen!r})
# A child started from a shell's background job inherits SIGINT ignored, and Python then
# installs no KeyboardInterrupt handler: restore it, so the test sees what a user's Ctrl-C does.
signal.signal(signal.SIGINT, signal.default_int_handler)
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.time()
try:
    {call}
    print("FINISHED")
except KeyboardInterrupt:
    print("INTERRUPTED", round(time.time() - t, 2))
print("ALIVE", len(fg.plan(scene, gen, seed=1).times) > 0)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or os.name == "nt", reason="needs POSIX signals")
@pytest.mark.parametrize(
    "call",
    [
        "fg.plan(blocked, gen, time_limit=600, max_iterations=10**12)",
        "fg.plan_many(blocked, gen, range(1, 100), time_limit=600, max_iterations=10**12)",
    ],
)
def test_ctrl_c_stops_planning(call):
    code = CHILD.format(scene=str(SCENE), gen=str(GENERATOR), call=call)
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "INTERRUPTED" in out.stdout and "ALIVE True" in out.stdout, out.stdout
    assert float(out.stdout.split("INTERRUPTED")[1].split()[0]) < 10


def test_a_planner_checks_the_problem_once_and_plans_like_plan(gen):
    scene = fg.Scene.load(str(SCENE))
    planner = fg.Planner(scene, gen, time_limit=5.0)
    assert planner.certified and "Planner(system=\"bicycle\"" in repr(planner)
    for seed in (1, 4):
        a = planner.plan(seed)
        b = fg.plan(scene, gen, seed=seed, time_limit=5.0)
        assert without_timing(a.to_json()) == without_timing(b.to_json())
    many = planner.plan_many([1, 4])
    assert [o.plan.duration for o in many] == [planner.plan(1).duration, planner.plan(4).duration]
    with pytest.raises(fg.FunnelError, match="unknown option `seeds`"):
        fg.Planner(scene, gen, seeds=[1])
    with pytest.raises(fg.FunnelError, match="seed must be an integer"):
        planner.plan("one")


def test_a_scene_in_state_coordinates_is_planned_by_trajectory_optimisation():
    # `plan` takes the planner the scene calls for (the library's entry point): a scene in
    # state coordinates goes to trajectory optimisation.
    evasive = fg.Scene.load(str(ROOT / "examples" / "scenes" / "pendulum_evasive.json"))
    assert evasive.coords == ("t", "theta")
    assert fg.Scene.load(str(SCENE)).coords is None
    assert fg.Scene.from_json(evasive.to_json()).to_dict() == evasive.to_dict()
    fixture = lambda name: fg.FunnelGenerator.load(str(ROOT / "tests" / "fixtures" / name))
    pendulum = fixture("pendulum_theta05.json")
    # One generator alone cannot climb past the obstacle: no schedule is feasible.
    with pytest.raises(fg.NoPlanFound, match="no schedule"):
        fg.plan(evasive, pendulum)
    gens = [fixture("pendulum_theta05_dwell.json"), fixture("pendulum_theta09_dwell.json")]
    planner = fg.Planner(evasive, gens, sequence=[0, 1, 0])
    assert planner.planner == "trajopt"
    p = planner.plan()
    assert p.stats["planner"] == "trajopt" and p.certified
    assert p.check(trials=20).passed
    with pytest.raises(fg.FunnelError, match="sequence"):
        fg.plan(evasive, gens, sequence=[0, 2])
