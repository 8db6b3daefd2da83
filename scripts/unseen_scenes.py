#!/usr/bin/env python3
"""Writes N random scenes in the reach-avoid format, of kinds the planner was never tuned on:
slaloms with 2-5 walls and gaps at random places, corridors of random boxes, discs and triangles
("clutter"), and zig-zag channels. Usage: python3 scripts/unseen_scenes.py OUT_DIR [N] [SEED]
Each scene is checked for a clear start; the planner decides whether it is solvable."""
import json
import math
import os
import random
import sys

out, n, seed = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 20, int(sys.argv[3]) if len(sys.argv) > 3 else 11
rng = random.Random(seed)
os.makedirs(out, exist_ok=True)


def clear(start, shapes):
    sx, sy = start
    for s in shapes:
        if "box" in s:
            b = s["box"]
            if b[0] - 0.6 < sx < b[2] + 0.6 and b[1] - 0.6 < sy < b[3] + 0.6:
                return False
        elif "disc" in s:
            c, r = s["disc"]["center"], s["disc"]["radius"]
            if math.hypot(sx - c[0], sy - c[1]) < r + 0.6:
                return False
        else:
            if any(math.hypot(sx - p[0], sy - p[1]) < 0.8 for p in s["polygon"]):
                return False
    return True


for k in range(n):
    kind = ["slalom", "clutter", "zigzag"][k % 3]
    w, h = rng.uniform(8, 14), rng.uniform(14, 20)
    ws = [-w / 2, -h / 2, w / 2, h / 2]
    obstacles = []
    if kind == "slalom":
        walls = rng.randint(2, 5)
        for i in range(walls):
            y = ws[1] + 3 + (h - 6) * (i + 0.5) / walls
            gap, half = rng.uniform(ws[0] + 2, ws[2] - 2), rng.uniform(1.0, 1.6)
            obstacles += [{"box": [ws[0], y - 0.2, gap - half, y + 0.2]}, {"box": [gap + half, y - 0.2, ws[2], y + 0.2]}]
    elif kind == "clutter":
        for _ in range(rng.randint(15, 40)):
            x, y, r = rng.uniform(ws[0], ws[2]), rng.uniform(ws[1] + 3, ws[3] - 3), rng.uniform(0.15, 0.6)
            obstacles.append(rng.choice([
                {"disc": {"center": [x, y], "radius": r}},
                {"box": [x - r, y - r, x + r, y + r]},
                {"polygon": [[x - r, y - r], [x + r, y - r], [x, y + r]]},
            ]))
    else:
        for i in range(4):
            y = ws[1] + 3 + (h - 6) * i / 3
            side = i % 2
            obstacles.append({"box": [ws[0], y - 0.25, ws[2] - 2.6, y + 0.25]} if side == 0 else {"box": [ws[0] + 2.6, y - 0.25, ws[2], y + 0.25]})
    start = [rng.uniform(ws[0] + 1, ws[2] - 1), ws[1] + 1.5, rng.uniform(-0.6, 0.6), 1.0]
    if not clear(start[:2], obstacles):
        start[0] = 0.0
    gx = rng.uniform(ws[0] + 1.5, ws[2] - 1.5)
    scene = {"workspace": ws, "obstacles": obstacles, "start": start,
             "goal": {"box": [gx - 1, ws[3] - 2.5, gx + 1, ws[3] - 0.5]}}
    obstacles[:] = [o for o in obstacles if not ("box" in o and o["box"][1] < ws[3] - 0.5 and o["box"][3] > ws[3] - 2.5 and o["box"][0] < gx + 1 and o["box"][2] > gx - 1)]
    with open(os.path.join(out, f"{kind}_{k:02d}.json"), "w") as f:
        json.dump(scene, f)
