#!/usr/bin/env python3
"""Writes the 3D forests of the flying robots into examples/scenes/robots/: vertical poles
(cylinders from the ground to the ceiling), a wall across the forest with one window, and
floating spheres, between a start and a goal box. One layout, scaled to each robot's speed:
the quadrotor flies it at 1 (40 m x 20 m x 8 m), the airplane at 3 (it flies at 3-5 m/s and
turns at most 1 rad/s). Each scene's `start` is the robot's full true state in its spec's
state order. Deterministic (seeded): the committed files are what this script writes.

    python3 scripts/make_forest3d.py examples/scenes/robots
"""
import json
import math
import os
import random
import sys

# (name, scale, start state in the spec's order at scale 1 positions, seed)
ROBOTS = [
    # px, py, pz, vx, vy, vz: hovering 2 m up at the west edge
    ("quadrotor", 1.0, lambda s: [2.0 * s, 0.0, 2.0 * s, 0.0, 0.0, 0.0], 11),
    # px, py, pz, psi (from +x), v: flying east at 4 m/s
    ("airplane", 3.0, lambda s: [2.0 * s, 0.0, 2.0 * s, 0.0, 4.0], 12),
]

POLES = 120
SPHERES = 8


def r3(x):
    return round(x, 3)


def forest(scale, start, seed):
    rng = random.Random(seed)
    s = scale
    x0, y0, z0, x1, y1, z1 = 0.0, -10.0 * s, 0.0, 40.0 * s, 10.0 * s, 8.0 * s
    goal = [36.0 * s, -2.0 * s, 1.0 * s, 39.0 * s, 2.0 * s, 4.0 * s]
    wall_x, wall_t = 25.0 * s, 0.3 * s
    # The window: 2 m x 2 m (scaled), centred on y = 0 at 2.5 m up.
    win = [-1.0 * s, 1.0 * s, 1.5 * s, 3.5 * s]  # y0, y1, z0, z1
    obstacles = []
    # The wall: four boxes round the window.
    obstacles.append({"box": [r3(wall_x), r3(y0), r3(z0), r3(wall_x + wall_t), r3(win[0]), r3(z1)]})
    obstacles.append({"box": [r3(wall_x), r3(win[1]), r3(z0), r3(wall_x + wall_t), r3(y1), r3(z1)]})
    obstacles.append({"box": [r3(wall_x), r3(win[0]), r3(z0), r3(wall_x + wall_t), r3(win[1]), r3(win[2])]})
    obstacles.append({"box": [r3(wall_x), r3(win[0]), r3(win[3]), r3(wall_x + wall_t), r3(win[1]), r3(z1)]})
    # Poles: rejection-sampled, at least 1.8 m apart (scaled), clear of the start, the goal,
    # the wall and the window's approach.
    poles = []
    while len(poles) < POLES:
        x, y = rng.uniform(x0 + 4.0 * s, x1 - 1.0 * s), rng.uniform(y0 + 0.5 * s, y1 - 0.5 * s)
        rad = rng.uniform(0.12, 0.25) * s
        if math.hypot(x - start[0], y - start[1]) < 3.0 * s:
            continue
        if goal[0] - 2.0 * s < x < goal[3] + 2.0 * s and goal[1] - 2.0 * s < y < goal[4] + 2.0 * s:
            continue
        if abs(x - wall_x) < 2.5 * s:
            continue
        if any(math.hypot(x - px, y - py) < 1.8 * s for px, py, _ in poles):
            continue
        poles.append((x, y, rad))
    for x, y, rad in poles:
        obstacles.append({"cylinder": {"center": [r3(x), r3(y)], "radius": r3(rad), "z": [r3(z0), r3(z1)]}})
    # Floating spheres, between the poles, clear of the start, the goal and the wall.
    spheres = 0
    while spheres < SPHERES:
        c = [rng.uniform(6.0 * s, 34.0 * s), rng.uniform(y0 + 2.0 * s, y1 - 2.0 * s), rng.uniform(1.5 * s, 6.5 * s)]
        rad = rng.uniform(0.4, 0.9) * s
        if abs(c[0] - wall_x) < 3.0 * s or any(math.hypot(c[0] - px, c[1] - py) < rad + pr + 0.8 * s for px, py, pr in poles):
            continue
        obstacles.append({"sphere": {"center": [r3(v) for v in c], "radius": r3(rad)}})
        spheres += 1
    return {
        "workspace": [r3(x0), r3(y0), r3(z0), r3(x1), r3(y1), r3(z1)],
        "obstacles": obstacles,
        "start": [r3(v) for v in start],
        "goal": {"box": [r3(v) for v in goal]},
    }


def main(out_dir):
    for name, scale, start, seed in ROBOTS:
        scene = forest(scale, start(scale), seed)
        path = os.path.join(out_dir, f"{name}_forest3d.json")
        # One obstacle a line: readable diffs, and a file a text editor opens.
        lines = [json.dumps(o, separators=(", ", ": ")) for o in scene["obstacles"]]
        text = "{\n"
        text += f' "workspace": {json.dumps(scene["workspace"])},\n'
        text += ' "obstacles": [\n  ' + ",\n  ".join(lines) + "\n ],\n"
        text += f' "start": {json.dumps(scene["start"])},\n'
        text += f' "goal": {json.dumps(scene["goal"])}\n}}\n'
        assert json.loads(text) == scene
        with open(path, "w") as f:
            f.write(text)
        print(f"{path}: {len(scene['obstacles'])} obstacles")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "examples/scenes/robots")
