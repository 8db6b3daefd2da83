"""The committed scenes are what their seeded scripts write: running
scripts/make_forest3d.py into an empty folder reproduces examples/scenes/robots/*_forest3d.json
byte for byte."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_3d_forests_are_what_their_script_writes(tmp_path):
    subprocess.run([sys.executable, str(ROOT / "scripts" / "make_forest3d.py"), str(tmp_path)], check=True)
    for name in ("quadrotor", "airplane"):
        fresh = (tmp_path / f"{name}_forest3d.json").read_bytes()
        committed = (ROOT / "examples" / "scenes" / "robots" / f"{name}_forest3d.json").read_bytes()
        assert fresh == committed, f"{name}: run python3 scripts/make_forest3d.py examples/scenes/robots"
