"""Shared fixtures of the clothloop Python tests: a small scene that keeps every test fast."""
import os
import pathlib

import pytest

import clothloop

SOURCE_DIR = pathlib.Path(os.environ.get("CLOTHLOOP_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
PROGRAM = os.environ.get("CLOTHLOOP_PROGRAM", str(SOURCE_DIR / "build" / "app" / "clothloop"))

# A 12 × 12-node, 0.3 m cloth seen by a 160 × 120 camera (fx = 525/4) from 0.5 m: the default
# scene's physics and perception at a fraction of the cost. One crumpling drop.
SMALL = {
    "cloth": {"size": [0.3, 0.3], "resolution": [12, 12]},
    "camera": {"width": 160, "height": 120, "fx": 131.25, "fy": 131.25, "distance": 0.5},
    "crumple": {"drops": 1},
}


@pytest.fixture(scope="session")
def small_scene():
    return clothloop.Scene.default().with_overrides(SMALL)


@pytest.fixture
def env(small_scene):
    return clothloop.FlattenEnv(small_scene, max_steps=3)
