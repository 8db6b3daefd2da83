#!/usr/bin/env python3
"""Writes examples/scenes/forest.json: 1200 small obstacles (boxes, discs, triangles) over a
40 m x 40 m workspace, kept clear of the start and the goal. Deterministic (seeded), so the
committed file is what this script prints: python3 scripts/make_forest.py > examples/scenes/forest.json
"""
import json
import math
import random

rng = random.Random(7)
start = [-17.0, -17.0, math.pi / 4, 1.0]
goal = [14.0, 14.0, 18.0, 18.0]
obstacles = []
while len(obstacles) < 1200:
    x, y = rng.uniform(-19.5, 19.5), rng.uniform(-19.5, 19.5)
    if math.hypot(x - start[0], y - start[1]) < 2.5 or (goal[0] - 1.5 < x < goal[2] + 1.5 and goal[1] - 1.5 < y < goal[3] + 1.5):
        continue
    kind = rng.random()
    r = rng.uniform(0.08, 0.22)
    if kind < 0.4:
        obstacles.append({"disc": {"center": [round(x, 3), round(y, 3)], "radius": round(r, 3)}})
    elif kind < 0.8:
        obstacles.append({"box": [round(x - r, 3), round(y - r, 3), round(x + r, 3), round(y + r, 3)]})
    else:
        a = rng.uniform(0, 2 * math.pi)
        pts = [[round(x + r * math.cos(a + k * 2 * math.pi / 3), 3), round(y + r * math.sin(a + k * 2 * math.pi / 3), 3)] for k in range(3)]
        obstacles.append({"polygon": pts})
scene = {"workspace": [-20, -20, 20, 20], "obstacles": obstacles, "start": start, "goal": {"box": goal}}
print(json.dumps(scene, separators=(",", ":")))
