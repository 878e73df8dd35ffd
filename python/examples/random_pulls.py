#!/usr/bin/env python3
"""Random pulls on a crumpled cloth: the smallest use of clothloop.FlattenEnv.

    PYTHONPATH=build/python python3 python/examples/random_pulls.py --steps 5 --seed 7

Each step grasps a random point of the cloth (a random pixel of the observed cloth mask),
pulls it in a random direction by a random distance within the action bounds, and prints the
reward (change of normalised coverage) and the flatness.
"""
import argparse

import numpy as np

import clothloop


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--small", action="store_true", help="a 12 x 12-node cloth and a 160 x 120 camera (fast)")
    args = parser.parse_args()

    scene = clothloop.Scene.default()
    if args.small:
        scene = scene.with_overrides({
            "cloth": {"size": [0.3, 0.3], "resolution": [12, 12]},
            "camera": {"width": 160, "height": 120, "fx": 131.25, "fy": 131.25, "distance": 0.5},
            "crumple": {"drops": 1},
        })
    env = clothloop.FlattenEnv(scene, max_steps=args.steps)
    rng = np.random.default_rng(args.seed)
    obs, info = env.reset(seed=args.seed)
    print(f"reset: coverage {info['flatness']['coverage']['normalised']:.1f} %, "
          f"global flatness {info['flatness']['global']['normalised']:.1f} %")
    for step in range(1, args.steps + 1):
        rows, cols = np.nonzero(obs["mask"])
        k = rng.integers(len(rows))
        angle = rng.uniform(0, 2 * np.pi)
        action = {"grasp_px": (float(cols[k]), float(rows[k])),
                  "direction": (np.cos(angle), np.sin(angle)),
                  "distance": rng.uniform(0.02, env.action_high[4])}
        obs, reward, terminated, truncated, info = env.step(action)
        print(f"step {step}: reward {reward:+.3f}, coverage {info['flatness']['coverage']['normalised']:.1f} %, "
              f"wrinkles {len(info['wrinkles'])}")
        if terminated or truncated:
            break


if __name__ == "__main__":
    main()
