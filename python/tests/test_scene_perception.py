"""Scenes and overrides, perceive() on real Kinect images, plan(), and the documented loop
against the command line it reproduces."""
import json
import os
import re
import subprocess
import sys

import h5py
import numpy as np
import pytest

import clothloop
from conftest import PROGRAM, SMALL, SOURCE_DIR

REAL = SOURCE_DIR / "tests" / "data" / "real"


def after_location(message):
    """An input error's message without its "file:line: " location."""
    return re.sub(r"^.*?:\d+: ", "", message)


def run_program(*args):
    return subprocess.run([PROGRAM, *map(str, args)], capture_output=True, text=True)


def test_scene_default_load_and_overrides(tmp_path):
    default = clothloop.Scene.default()
    assert default.camera.width == 640 and default.calibration["flat_area_m2"] == 0.25
    small = default.with_overrides({"cloth.resolution": [12, 12], "camera": {"width": 160, "height": 120}})
    assert small.camera.width == 160 and small.camera.height == 120
    assert "resolution: [12, 12]" in small.yaml
    # Overrides keep every digit of a float.
    precise = default.with_overrides({"sim": {"timestep": 1 / 300}})
    assert repr(1 / 300) in precise.yaml
    # A resized cloth's coverage is relative to its own area, not the calibration's.
    assert default.with_overrides({"cloth": {"size": [0.3, 0.3]}}).calibration["flat_area_m2"] is None
    path = tmp_path / "scene.yaml"
    path.write_text(small.yaml)
    loaded = clothloop.Scene.load(path)
    assert loaded.camera.width == 160 and loaded.source == str(path)
    assert loaded.calibration["global"] is None  # no calibration beside it


@pytest.mark.parametrize(
    "overrides, yaml_text, expected",
    [
        ({"cloth": {"bogus": 1}}, "cloth:\n  bogus: 1\n", "cloth: unknown key 'bogus'"),
        ({"clth.size": [0.3, 0.3]}, "clth:\n  size: [0.3, 0.3]\n", "scene: unknown key 'clth'"),
        ({"cloth": {"resolution": [1, 12]}}, "cloth:\n  resolution: [1, 12]\n", "cloth: 'resolution'"),
        ({"sim": {"timestep": float("nan")}}, "sim:\n  timestep: .nan\n", "sim: 'timestep'"),
        ({"camera": {"noise": "loud"}}, "camera:\n  noise: loud\n", "camera: 'noise'"),
    ],
)
def test_bad_overrides_raise_the_command_lines_message(tmp_path, overrides, yaml_text, expected):
    with pytest.raises(clothloop.InputError) as raised:
        clothloop.Scene.default().with_overrides(overrides)
    python_message = str(raised.value)
    assert expected in python_message
    # The same scene as a file: the command line's message after "file:line: " is identical.
    path = tmp_path / "bad.yaml"
    path.write_text(yaml_text)
    run = run_program("crumple", "--scene", path, "--out", tmp_path / "x.ply")
    assert run.returncode == 2
    cli_message = run.stderr.strip().splitlines()[-1]
    assert after_location(cli_message) == after_location(python_message), (cli_message, python_message)
    assert python_message.startswith("<default scene> with overrides:")


@pytest.mark.parametrize("name", ["cloD00023.png", "cloD02321.png"])
def test_perceive_real_kinect_image_matches_the_command_line(tmp_path, name):
    depth = clothloop.load_depth(REAL / name)
    assert depth.dtype == np.float32 and depth.shape == (480, 640) and depth.max() < 3.0
    perception = clothloop.perceive(depth, clothloop.Camera.kinect_v1(), method="geometry")
    assert perception.parameter_set == "kinect_v1"
    assert perception.mask.sum() > 20000
    assert perception.height_map.shape == (480, 640) and perception.height_map.dtype == np.float32
    assert len(perception.wrinkles) >= 1
    out = tmp_path / "p.json"
    run = run_program("perceive", "--depth", REAL / name, "--method", "geometry", "--out", out)
    assert run.returncode == 0, run.stderr
    cli = json.loads(out.read_text())
    assert perception.flatness["global"]["raw"] == cli["flatness"]["global"]["raw"]
    assert perception.flatness["coverage"]["raw"] == cli["flatness"]["coverage"]["raw"]
    assert len(perception.wrinkles) == len(cli["wrinkles"])
    for ours, theirs in zip(perception.wrinkles, cli["wrinkles"]):
        assert ours["score"] == theirs["score"] and ours["centre_px"] == theirs["centre_px"]
    action = clothloop.plan(perception)
    assert action is not None and abs(np.hypot(*action["direction"]) - 1) < 1e-12


def test_perceive_and_plan_refuse_bad_input():
    camera = clothloop.Camera(160, 120, 131.25, 131.25)
    with pytest.raises(ValueError, match="2-D"):
        clothloop.perceive(np.zeros((120, 160, 3)), camera)
    with pytest.raises(ValueError, match="pixel"):
        clothloop.perceive(np.full((120, 160), -1.0), camera)
    with pytest.raises(ValueError):
        clothloop.perceive(np.full((10, 10), 1.0), camera)  # does not match the camera
    with pytest.raises(ValueError, match="method"):
        clothloop.perceive(np.full((120, 160), 1.0), camera, method="magic")
    depth = clothloop.load_depth(REAL / "cloD00023.png")
    perception = clothloop.perceive(depth, clothloop.Camera.kinect_v1())
    with pytest.raises(ValueError, match="clustering"):
        clothloop.plan(perception, method="clustering")  # plans on clustering wrinkles
    with pytest.raises(ValueError, match="lookahead"):
        clothloop.plan(perception, method="lookahead")  # needs the simulated state (issue 15)
    with pytest.raises(ValueError, match="pose"):
        clothloop.Camera(160, 120, 100, 100, pose=np.ones((4, 4)))


def test_python_loop_reproduces_clothloop_flatten(tmp_path, small_scene):
    """The loop of docs/python.md does what `clothloop flatten` does, bit for bit."""
    scene_path = tmp_path / "scene.yaml"
    scene_path.write_text(small_scene.with_overrides({"planner": {"max_iterations": 3}}).yaml)
    calibration = json.loads((SOURCE_DIR / "scenes" / "default.calibration.json").read_text())
    del calibration["flat_area_m2"]  # the small cloth's own area
    (tmp_path / "scene.calibration.json").write_text(json.dumps(calibration))
    scene = clothloop.Scene.load(scene_path)

    # The documented loop.
    env = clothloop.FlattenEnv(scene)
    obs, info = env.reset()  # the scene's seed and crumple.drops, as `clothloop run`
    env.get_state().save(tmp_path / "start.ply")
    history = [info["flatness"]]
    observations = [obs]
    for iteration in range(3):
        action = clothloop.plan(env.perception, scene=scene, iteration=iteration)
        if action is None:
            break
        obs, reward, terminated, truncated, info = env.step(action)
        history.append(info["flatness"])
        observations.append(obs)
        if terminated:
            break
    env.get_state().save(tmp_path / "python_final.ply")

    run = run_program("flatten", "--scene", scene_path, "--state", tmp_path / "start.ply",
                      "--out", tmp_path / "episode", "--quiet", "--record")
    assert run.returncode == 0, run.stderr
    log = [json.loads(line) for line in (tmp_path / "episode" / "log.jsonl").read_text().splitlines()]
    assert [record["flatness"] for record in log] == history
    assert (tmp_path / "episode" / "final.ply").read_bytes() == (tmp_path / "python_final.ply").read_bytes()
    # The recording (--record, read with h5py) holds the observations the Python loop saw.
    with h5py.File(tmp_path / "episode" / "episode.h5", "r") as recorded:
        assert recorded["depth"].shape[0] == len(observations) == len(log)
        for t, seen in enumerate(observations):
            assert np.array_equal(recorded["depth"][t], seen["depth"])
            assert np.array_equal(recorded["rgb"][t], seen["rgb"])
            assert np.array_equal(recorded["mask"][t].astype(bool), seen["mask"])
        assert list(recorded["flatness/global_raw"]) == [f["global"]["raw"] for f in history]
        assert recorded.attrs["halt_reason"] == json.loads((tmp_path / "episode" / "summary.json").read_text())["halt_reason"]
    # And the loop flattened the crumpled cloth.
    assert history[-1]["coverage"]["raw"] > history[0]["coverage"]["raw"]


def test_example_random_pulls_runs(tmp_path):
    example = SOURCE_DIR / "python" / "examples" / "random_pulls.py"
    run = subprocess.run([sys.executable, str(example), "--small", "--steps", "2", "--seed", "3"],
                         capture_output=True, text=True, env=dict(os.environ), timeout=300)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    assert lines[0].startswith("reset") and len(lines) >= 2
    assert [line.split(":")[0] for line in lines[1:]] == [f"step {k}" for k in range(1, len(lines))]
