#!/usr/bin/env python3
"""Steps per second of FlattenEnv and VectorEnv, and the share of a step spent outside C++.

    PYTHONPATH=build/python python3 python/examples/throughput.py --steps 20

The same pulls (fixed seed) on the small test scene (12 × 12 nodes, 160 × 120 camera) or, with
--full, the default scene. "binding overhead" is 1 − (time inside C++, info["core_wall_s"]) /
(time of env.step seen from Python): array copies, dict building, action checks.
"""
import argparse
import time

import numpy as np

import clothloop

SMALL = {"cloth": {"size": [0.3, 0.3], "resolution": [12, 12]},
         "camera": {"width": 160, "height": 120, "fx": 131.25, "fy": 131.25, "distance": 0.5},
         "crumple": {"drops": 1}}


def pulls(rng, count):
    """`count` array actions [x, y, dx, dy, distance] near the table centre."""
    angles = rng.uniform(0, 2 * np.pi, count)
    return [np.array([*rng.uniform(-0.08, 0.08, 2), np.cos(a), np.sin(a), rng.uniform(0.02, 0.06)]) for a in angles]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--full", action="store_true", help="the default scene (40 × 40 nodes, 640 × 480)")
    args = parser.parse_args()
    scene = clothloop.Scene.default() if args.full else clothloop.Scene.default().with_overrides(SMALL)
    actions = pulls(np.random.default_rng(1), args.steps)

    env = clothloop.FlattenEnv(scene, max_steps=args.steps)
    env.reset(seed=1)
    python_s = core_s = 0.0
    for action in actions:
        start = time.perf_counter()
        *_, info = env.step(action)
        python_s += time.perf_counter() - start
        core_s += info["core_wall_s"]
    print(f"FlattenEnv: {args.steps / python_s:.2f} steps/s, binding overhead {100 * (1 - core_s / python_s):.2f} %")

    vector = clothloop.VectorEnv(2, scene, max_steps=args.steps)
    vector.reset(seed=1)
    start = time.perf_counter()
    for action in actions:
        vector.step([action, action])
    vector_s = time.perf_counter() - start
    vector.close()
    print(f"VectorEnv(2): {2 * args.steps / vector_s:.2f} steps/s, "
          f"{(2 * args.steps / vector_s) / (args.steps / python_s):.2f} x one env")


if __name__ == "__main__":
    main()
