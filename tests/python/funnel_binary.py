"""The `funnel` binary the tests that compare with the command line run.

`$FUNNEL_BIN` when set (scripts/test.sh sets it to the binary its `cargo test` built), else the
newest of the builds under `target/`: `ci` (the test suite's profile), `release` and `debug`.
"""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ("ci", "release", "debug")


def funnel_binary():
    """The `funnel` executable to run, or None when there is none; a `$FUNNEL_BIN` that names no
    executable fails the test rather than skip it."""
    if "FUNNEL_BIN" in os.environ:
        exe = Path(os.environ["FUNNEL_BIN"])
        if not (exe.is_file() and os.access(exe, os.X_OK)):
            pytest.fail(f"FUNNEL_BIN={exe} names no executable file")
        return exe
    found = [ROOT / "target" / p / "funnel" for p in PROFILES]
    found = [c for c in found if c.is_file() and os.access(c, os.X_OK)]
    return max(found, key=lambda c: c.stat().st_mtime) if found else None
