#!/usr/bin/env python3
"""Writes hairpin scenes: two lanes of width W side by side, split by a wall 0.2 m thick, joined
above the wall's end by a turning space W high. The car starts at the bottom of the left lane
heading up at 0.5 m/s and must reach the bottom of the right lane, so it has to turn through
180° in a space 2W + 0.2 wide. Narrow hairpins need tight turns, that is a large steering
range u_r2 in the generator's region. Usage: python3 scripts/hairpin_scenes.py OUT_DIR [W ...]
(default widths 0.6 0.7 0.8 0.9 1.0 1.1 1.2 1.4 1.6); writes OUT_DIR/hairpin_W.json."""
import json
import os
import sys

WALL = 0.2
out = sys.argv[1]
widths = [float(w) for w in sys.argv[2:]] or [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4, 1.6]
os.makedirs(out, exist_ok=True)
for w in widths:
    x0, x1 = -WALL / 2 - w, WALL / 2 + w
    y0, tip, y1 = -4.0, 2.0, 2.0 + w
    scene = {
        "workspace": [x0, y0, x1, y1],
        "obstacles": [
            {"box": [-WALL / 2, y0, WALL / 2, tip]},  # the wall between the lanes
            {"box": [x0 - 0.5, y0 - 0.5, x0, y1 + 0.5]},  # the outer walls
            {"box": [x1, y0 - 0.5, x1 + 0.5, y1 + 0.5]},
            {"box": [x0 - 0.5, y1, x1 + 0.5, y1 + 0.5]},
        ],
        "start": [-WALL / 2 - w / 2, -3.4, 0, 0.5],
        "goal": {"box": [WALL / 2, y0, x1, -2.5]},
    }
    with open(os.path.join(out, f"hairpin_{w:.1f}.json"), "w") as f:
        json.dump(scene, f, indent=1)
