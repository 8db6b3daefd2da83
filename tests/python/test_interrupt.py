"""Ctrl-C stops long calls from Python: verification, synthesis, planning and plan checks raise KeyboardInterrupt
soon after SIGINT instead of running to the end, and the interpreter carries on.

Each case runs in a child interpreter that sends itself SIGINT half a second into a call that
would take minutes; the child must report the interrupt and exit within the bound below. A call
that ignored Ctrl-C would run past the bound, and `subprocess.run` then fails the test.
"""

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# Far less than the calls below would take uninterrupted (minutes), far more than stopping
# takes (one verification run or one SDP, well under a second for these systems).
BOUND_S = 60

CHILD = """
import os, signal, threading, time, funnelgen
def run():
    {call}
# A child started from a shell's background job inherits SIGINT ignored, and Python then
# installs no KeyboardInterrupt handler: restore it, so the test sees what a user's Ctrl-C does.
signal.signal(signal.SIGINT, signal.default_int_handler)
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.time()
try:
    run()
    print("FINISHED")
except KeyboardInterrupt:
    print("INTERRUPTED", round(time.time() - t, 2))
# The interpreter is fine afterwards.
print("ALIVE", funnelgen.Polynomial.var("x").degree())
"""


def run_child(call):
    code = CHILD.format(call=call)
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                         timeout=BOUND_S, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_ctrl_c_stops_a_long_verification():
    out = run_child('funnelgen.FunnelGenerator.load("tests/fixtures/bicycle.json").verify(trials=1000000)')
    assert "INTERRUPTED" in out and "ALIVE 1" in out, out


def test_ctrl_c_stops_a_synthesis():
    out = run_child('funnelgen.synthesize(funnelgen.System.load("examples/bicycle.toml"))')
    assert "INTERRUPTED" in out and "ALIVE 1" in out, out


def test_ctrl_c_stops_a_plan_that_cannot_succeed():
    # A wall across the workspace: no plan exists, and the limits allow ten minutes of search.
    call = """
    import json
    scene = json.load(open("examples/scenes/reach_avoid.json"))
    scene["obstacles"].append({"box": [-5.0, 4.0, 5.0, 4.4]})
    g = funnelgen.FunnelGenerator.load("tests/fixtures/bicycle.json")
    funnelgen.plan(funnelgen.Scene.from_dict(scene), g, time_limit=600.0, max_iterations=10**9)
    """
    out = run_child(textwrap.indent(textwrap.dedent(call).strip(), "    ").strip())
    assert "INTERRUPTED" in out and "ALIVE 1" in out, out


def test_ctrl_c_stops_a_long_plan_check():
    call = """
    p = funnelgen.plan(funnelgen.Scene.load("examples/scenes/reach_avoid.json"),
                       funnelgen.FunnelGenerator.load("tests/fixtures/bicycle.json"), seed=1)
    p.check(trials=500_000)  # under the check's step limit, hours of work
    """
    out = run_child(textwrap.indent(textwrap.dedent(call).strip(), "    ").strip())
    assert "INTERRUPTED" in out and "ALIVE 1" in out, out
