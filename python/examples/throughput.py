#!/usr/bin/env python3
"""Steps per second of FlattenEnv and VectorEnv, and the share of a step spent outside C++.

    PYTHONPATH=build/python python3 python/examples/throughput.py --steps 20

The same pulls (fixed seed) on the small test scene (12 × 12 nodes, 160 × 120 camera) or, with
--full, the default scene. "binding overhead" is 1 − (time inside C++, info["core_wall_s"]) /
(time of env.step seen from Python): array copies, dict building, action checks. "x one env"
compares a VectorEnv's steps per second with one FlattenEnv doing the same episodes (the same
seeds and pulls) one after the other.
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
    parser.add_argument("--envs", type=int, default=2, help="environments in the VectorEnv")
    parser.add_argument("--modes", default="threads,processes", help="VectorEnv modes to measure, comma-separated")
    args = parser.parse_args()
    scene = clothloop.Scene.default() if args.full else clothloop.Scene.default().with_overrides(SMALL)
    actions = pulls(np.random.default_rng(1), args.steps)

    # The baseline does the vector's work one environment after the other: the same seeds
    # (VectorEnv's environment i gets seed 1 + i) and the same pulls.
    env = clothloop.FlattenEnv(scene, max_steps=args.steps)
    python_s = core_s = 0.0
    for i in range(args.envs):
        env.reset(seed=1 + i)
        for action in actions:
            start = time.perf_counter()
            *_, info = env.step(action)
            python_s += time.perf_counter() - start
            core_s += info["core_wall_s"]
    one_env = args.envs * args.steps / python_s
    print(f"FlattenEnv: {one_env:.2f} steps/s, binding overhead {100 * (1 - core_s / python_s):.2f} %")

    for mode in args.modes.split(","):
        vector = clothloop.VectorEnv(args.envs, scene, mode=mode, max_steps=args.steps)
        vector.reset(seed=1)
        busy_s = slowest_s = 0.0  # each environment's time in C++, and the slowest one's per step
        start = time.perf_counter()
        for action in actions:
            *_, infos = vector.step([action] * args.envs)
            core = [info["core_wall_s"] for info in infos]
            busy_s, slowest_s = busy_s + sum(core), slowest_s + max(core)
        vector_s = time.perf_counter() - start
        vector.close()
        # Lock-step use: the share of the environments' time not spent waiting for the slowest
        # one of their batch (1 when all take as long).
        print(f"VectorEnv({args.envs}, mode={mode}): {args.envs * args.steps / vector_s:.2f} steps/s, "
              f"{(args.envs * args.steps / vector_s) / one_env:.2f} x one env, "
              f"lock-step use {busy_s / (args.envs * slowest_s):.2f}")

    # Asynchronous: each environment gets its next pull as soon as its last one has settled.
    vector = clothloop.VectorEnv(args.envs, scene, max_steps=args.steps)
    vector.reset(seed=1)
    taken = [0] * args.envs
    start = time.perf_counter()
    vector.send([actions[0]] * args.envs)
    for _ in range(args.envs * args.steps):
        (i,), *_ = vector.recv()
        taken[i] += 1
        if taken[i] < args.steps:
            vector.send([actions[taken[i]]], env_ids=[i])
    vector_s = time.perf_counter() - start
    vector.close()
    print(f"VectorEnv({args.envs}, send/recv): {args.envs * args.steps / vector_s:.2f} steps/s, "
          f"{(args.envs * args.steps / vector_s) / one_env:.2f} x one env")


if __name__ == "__main__":
    main()
