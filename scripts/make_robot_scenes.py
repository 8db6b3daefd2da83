#!/usr/bin/env python3
"""Writes the scenes of the example robots (examples/robots/*.toml) into
examples/scenes/robots/: for each robot a slalom (three walls that force the path left, right
and left again, the paper's reach-avoid layout) and a forest (30 seeded obstacles between a
start and a goal). Each scene's `start` is the robot's full true state in its spec's state
order. Deterministic: the committed files are what this script writes.

    python3 scripts/make_robot_scenes.py examples/scenes/robots
"""
import json
import math
import os
import random
import sys

# (name, start state in the spec's order); every robot starts at (0, -6) heading +y at 1 m/s,
# the point robot at rest.
ROBOTS = [
    ("unicycle", [0.0, -6.0, math.pi / 2, 1.0]),  # px, py, psi (from +x), s
    ("unicycle_y", [0.0, -6.0, 0.0, 1.0]),  # px, py, psi (from +y), s
    ("point_robot", [0.0, -6.0, 0.0, 0.0]),  # px, py, vx, vy
    ("steering_car", [0.0, -6.0, math.pi / 2, 0.0, 1.0]),  # px, py, psi, delta, s
]


def slalom(start):
    return {
        "workspace": [-5, -8, 5, 8],
        "obstacles": [
            {"box": [-5, -3.3, 1.0, -2.7]},
            {"box": [-1.0, -0.3, 5, 0.3]},
            {"box": [-5, 2.7, 1.0, 3.3]},
        ],
        "start": start,
        "goal": {"box": [-1, 5, 1, 7]},
    }


def forest(start, seed=11, count=30, gap=0.6):
    """`count` discs and boxes of radius 0.2-0.45 m in x in [-5.5, 5.5], y in [-4.5, 4.5], at
    least `gap` apart and 2 m from the start."""
    rng = random.Random(seed)
    obstacles = []
    goal = [-1.0, 5.0, 1.0, 7.0]
    for _ in range(100000):
        if len(obstacles) == count:
            break
        x, y = rng.uniform(-5.5, 5.5), rng.uniform(-4.5, 4.5)
        r = rng.uniform(0.2, 0.45)
        if math.hypot(x - start[0], y - start[1]) < 2.0:
            continue
        if any(math.hypot(x - o[0], y - o[1]) < o[2] + r + gap for o in obstacles):
            continue
        obstacles.append((x, y, r))
    else:
        raise SystemExit(f"could not place {count} obstacles {gap} m apart")
    shapes = []
    for k, (x, y, r) in enumerate(obstacles):
        if k % 2 == 0:
            shapes.append({"disc": {"center": [round(x, 3), round(y, 3)], "radius": round(r, 3)}})
        else:
            shapes.append({"box": [round(x - r, 3), round(y - r, 3), round(x + r, 3), round(y + r, 3)]})
    return {"workspace": [-6, -8, 6, 8], "obstacles": shapes, "start": start, "goal": {"box": goal}}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "examples/scenes/robots"
    os.makedirs(out, exist_ok=True)
    for name, start in ROBOTS:
        for kind, scene in (("slalom", slalom(start)), ("forest", forest(start))):
            with open(os.path.join(out, f"{name}_{kind}.json"), "w") as f:
                json.dump(scene, f, indent=1)
                f.write("\n")


if __name__ == "__main__":
    main()
