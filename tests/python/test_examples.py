"""The Python examples (examples/python/) run as their docstrings say, and type-check strictly.

Each example runs as `python examples/python/<name>.py OUTDIR` in a subprocess of this
interpreter (so it imports the same funnelgen); the files it promises must be there and hold
what their names say.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import funnelgen

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"


def run_example(name, out, timeout=300):
    env = dict(os.environ, MPLBACKEND="Agg")
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / name), str(out)], capture_output=True, text=True, cwd=ROOT, env=env, timeout=timeout
    )
    seconds = time.perf_counter() - start
    assert run.returncode == 0, f"{name} failed (exit {run.returncode}):\n{run.stdout}\n{run.stderr}"
    print(f"{name}: {seconds:.1f} s\n{run.stdout}")
    return run.stdout


def non_empty(path):
    assert path.is_file(), f"{path.name} was not written"
    assert path.stat().st_size > 0, f"{path.name} is empty"
    return path


def test_pipeline(tmp_path):
    out = tmp_path / "pipeline"
    stdout = run_example("pipeline.py", out)
    assert "pendulum: u_r in" in stdout and "check:" in stdout
    gen = funnelgen.FunnelGenerator.load(str(non_empty(out / "pendulum.json")))
    assert gen.certified and gen.certificate["monte_carlo"]["trials"] == 200
    plan = json.loads(non_empty(out / "reach_avoid.plan.json").read_text())
    assert plan["format"] == "funnelgen.plan/1"
    svg = non_empty(out / "reach_avoid.svg").read_text()
    assert svg.lstrip().startswith(("<svg", "<?xml")) and svg.rstrip().endswith("</svg>")
    assert non_empty(out / "reach_avoid.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"


def test_library_on_dask(tmp_path):
    pytest.importorskip("distributed")
    pytest.importorskip("matplotlib")
    out = tmp_path / "library"
    stdout = run_example("library_dask.py", out)
    assert stdout.count("tracking ") >= 5
    assert non_empty(out / "pendulum_library.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    generators = sorted(out.glob("pendulum_tracking_*.json"))
    assert generators, "no generator of the library was written"
    for g in generators:
        assert funnelgen.FunnelGenerator.load(str(g)).certified


def test_evasive(tmp_path):
    out = tmp_path / "evasive"
    stdout = run_example("evasive.py", out)
    assert "without shells: no sound plan" in stdout
    assert stdout.count(": sound") == 2 and "passed True" in stdout
    plan = json.loads(non_empty(out / "evasive.plan.json").read_text())
    assert plan["format"] == "funnelgen.plan/1" and plan["scene"]["coords"] == ["t", "theta"]
    assert len(plan["segments"]) == 3
    assert all(g["certificate"]["shells"] for g in plan["generators"])
    assert non_empty(out / "evasive.svg").read_text().rstrip().endswith("</svg>")
    if (out / "evasive.png").exists():
        assert (out / "evasive.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def run_mypy(*targets, tmp_path):
    pytest.importorskip("mypy")
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(tmp_path / "mypy-cache"), *map(str, targets)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert run.returncode == 0, f"mypy --strict {' '.join(map(str, targets))}:\n{run.stdout}\n{run.stderr}"


def test_examples_type_check_strictly(tmp_path):
    run_mypy("examples/python", tmp_path=tmp_path)


def test_batch_and_plot_type_check_strictly(tmp_path):
    # As modules (-m), found where this funnelgen is installed: a file path in site-packages
    # would make mypy take the whole site-packages folder for user code.
    run_mypy("-m", "funnelgen.batch", "-m", "funnelgen.plot", tmp_path=tmp_path)
