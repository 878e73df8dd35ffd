"""FlattenEnv: the Gymnasium-style contract, determinism, exact state branching, bad input."""
import math

import numpy as np
import pytest

import clothloop


def pull_towards_outside(info):
    """A valid pull: the largest wrinkle's planned action, or a fixed pull if there is none."""
    action = clothloop.plan(info["perception"])
    if action is None:
        action = {"grasp_xy": (0.1, 0.0), "direction": (1.0, 0.0), "distance": 0.05}
    return action


def test_errors_are_value_and_runtime_errors():
    assert issubclass(clothloop.InputError, ValueError)
    assert issubclass(clothloop.SimulationError, RuntimeError)


def test_reset_and_step_follow_the_gymnasium_contract(env):
    obs, info = env.reset(seed=5)
    shapes = env.observation_shapes
    assert shapes == {"depth": (120, 160), "rgb": (120, 160, 3), "mask": (120, 160)}
    assert obs["depth"].dtype == np.float32 and obs["depth"].shape == shapes["depth"]
    assert obs["rgb"].dtype == np.uint8 and obs["rgb"].shape == shapes["rgb"]
    assert obs["mask"].dtype == np.bool_ and obs["mask"].shape == shapes["mask"]
    # Depth in metres along the optical axis: the table is 0.5 m below the camera.
    seen = obs["depth"][obs["depth"] > 0]
    assert seen.size > 0 and 0.44 < np.median(seen) < 0.51
    assert obs["mask"].any()
    for key in ("global", "local", "coverage"):
        assert set(info["flatness"][key]) == {"raw", "normalised"}
    assert isinstance(info["camera"], clothloop.Camera) and info["camera"].width == 160
    assert info["camera"].pose.shape == (4, 4) and info["camera"].pose[2, 3] == pytest.approx(0.5)
    assert isinstance(info["wrinkles"], list)
    for rank, w in enumerate(info["wrinkles"], start=1):
        assert w["rank"] == rank and {"score", "centre_px", "centre_m", "length_mm"} <= set(w)
    assert info["sim_time_s"] == 0.0 and info["steps"] == 0  # a fresh simulator, as an episode starts

    low, high = env.action_low, env.action_high
    assert low.shape == high.shape == (5,) and np.all(low < high)
    assert high[4] == pytest.approx(0.24)  # planner.pull_max
    result = env.step(pull_towards_outside(info))
    assert len(result) == 5
    obs2, reward, terminated, truncated, info2 = result
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info2["steps"] == 1 and info2["sim_time_s"] > info["sim_time_s"]
    assert obs2["depth"].shape == shapes["depth"]
    # The reward is the change of normalised coverage, as a fraction.
    before = info["flatness"]["coverage"]["normalised"]
    after = info2["flatness"]["coverage"]["normalised"]
    assert reward == pytest.approx((after - before) / 100.0)


def test_truncated_after_max_steps(small_scene):
    env = clothloop.FlattenEnv(small_scene, max_steps=1)
    _, info = env.reset(seed=2)
    _, _, terminated, truncated, _ = env.step(pull_towards_outside(info))
    assert truncated != terminated or not truncated  # never both
    assert truncated or terminated


def test_same_seed_gives_identical_observations(env):
    obs_a, info_a = env.reset(seed=11)
    obs_b, info_b = env.reset(seed=11)
    for key in obs_a:
        assert np.array_equal(obs_a[key], obs_b[key])
    assert info_a["flatness"] == info_b["flatness"]
    action = pull_towards_outside(info_a)
    step_b = env.step(action)
    env.reset(seed=11)
    step_a = env.step(action)
    for key in step_a[0]:
        assert np.array_equal(step_a[0][key], step_b[0][key])
    assert step_a[1] == step_b[1]
    obs_c, _ = env.reset(seed=12)
    assert not np.array_equal(obs_a["depth"], obs_c["depth"])


def test_set_state_branches_have_identical_futures(env):
    _, info = env.reset(seed=4)
    state = env.get_state()
    action = pull_towards_outside(info)
    futures = []
    for _ in range(2):
        env.set_state(state)
        obs, reward, _, _, info_after = env.step(action)
        futures.append((obs, reward, env.get_state()))
    (obs1, r1, s1), (obs2, r2, s2) = futures
    for key in obs1:
        assert np.array_equal(obs1[key], obs2[key])
    assert r1 == r2
    assert np.array_equal(s1.positions, s2.positions) and np.array_equal(s1.velocities, s2.velocities)
    # The restored state is the one taken, exactly.
    env.set_state(state)
    again = env.get_state()
    assert np.array_equal(again.positions, state.positions)
    assert np.array_equal(again.velocities, state.velocities)
    assert again.time_s == state.time_s
    # A different pull from the same state leads elsewhere.
    env.set_state(state)
    other = dict(action, distance=action["distance"] / 2)
    env.step(other)
    assert not np.array_equal(env.get_state().positions, s1.positions)


def test_cloth_state_arrays_and_ply_round_trip(env, tmp_path):
    env.reset(seed=3)
    state = env.get_state()
    n = len(state)
    assert n == 144 and state.grid == (12, 12)
    assert state.positions.shape == (n, 3) and state.positions.dtype == np.float64
    assert state.velocities.shape == (n, 3) and state.velocities.dtype == np.float64
    assert state.faces.shape == (2 * 11 * 11, 3) and state.faces.max() == n - 1
    assert state.masses.sum() == pytest.approx(0.1)
    path = tmp_path / "state.ply"
    state.save(path)
    loaded = clothloop.ClothState.load(path)
    assert np.array_equal(loaded.positions, state.positions)
    assert np.array_equal(loaded.velocities, state.velocities)
    assert np.array_equal(loaded.faces, state.faces)
    # reset from the saved file starts where the state was.
    env.reset(seed=3, options={"state": str(path)})
    assert np.array_equal(env.get_state().positions, state.positions)
    moved = state.with_positions_velocities(state.positions + [0.0, 0.0, 0.001], state.velocities)
    assert np.array_equal(moved.positions[:, 2], state.positions[:, 2] + 0.001)
    with pytest.raises(ValueError, match="positions"):
        state.with_positions_velocities(state.positions[:5], state.velocities)


def test_flat_cloth_reads_flat(env):
    _, info = env.reset(seed=1, options={"drops": 0})
    flatness = info["flatness"]
    assert flatness["global"]["normalised"] == pytest.approx(100.0, abs=2.0)
    assert flatness["coverage"]["normalised"] == pytest.approx(100.0, abs=3.0)
    assert flatness["coverage"]["raw"] == pytest.approx(1.0, abs=0.03)
    assert info["coverage_mesh"] == pytest.approx(1.0, abs=0.02)
    assert info["wrinkles"] == []


@pytest.mark.parametrize(
    "action, field",
    [
        ({"grasp_xy": (5.0, 0.0), "direction": (1, 0), "distance": 0.05}, "grasp_xy"),
        ({"grasp_xy": (0.0, 0.0), "direction": (1, 0), "distance": 0.5}, "distance"),
        ({"grasp_xy": (0.0, 0.0), "direction": (0, 0), "distance": 0.05}, "direction"),
        ({"grasp_xy": (0.0, math.nan), "direction": (1, 0), "distance": 0.05}, "grasp_xy"),
        ({"grasp_xy": (0.0, 0.0), "direction": (1, 0), "distance": 0.05, "speed": 1}, "speed"),
        ({"grasp_px": (1000, 5), "direction": (1, 0), "distance": 0.05}, "grasp_px"),
        ({"direction": (1, 0), "distance": 0.05}, "grasp"),
        (np.array([0.0, 0.0, 1.0, 0.0]), "5 numbers"),
        (np.array([0.0, 0.0, 1.0, 0.0, -0.01]), "distance"),
        (np.array([0.0, 0.0, 1.0, math.inf, 0.05]), "direction"),
    ],
)
def test_bad_actions_raise_naming_the_field(env, action, field):
    env.reset(seed=1, options={"drops": 0})
    before = env.get_state().positions
    with pytest.raises(clothloop.InputError, match=field):
        env.step(action)
    # Nothing happened: the environment is still usable and unchanged.
    assert np.array_equal(env.get_state().positions, before)


def test_array_action_within_bounds_is_accepted(env):
    env.reset(seed=1, options={"drops": 0})
    action = np.array([0.1, 0.0, 1.0, 0.0, 0.03])
    assert np.all(action >= env.action_low) and np.all(action <= env.action_high)
    _, _, _, _, info = env.step(action)
    assert info["drag_distance_m"] == pytest.approx(0.03)
    # The whole cloth followed the pull along +x.
    assert env.get_state().positions[:, 0].mean() > 0.005


def test_reset_until_flatness_drops_again_until_the_first_observation_reads_crumpled(env):
    # Without drops the cloth starts flat (100 %); until_flatness keeps dropping it.
    _, info = env.reset(seed=3, options={"drops": 0, "until_flatness": 60, "max_drops": 8})
    crumple = info["crumple"]
    assert 1 <= crumple["drops"] <= 8
    assert crumple["reached"] == (info["flatness"]["global"]["normalised"] <= 60)
    if not crumple["reached"]:
        assert crumple["drops"] == 8
    # The same seed and options give the same start; the plain drops are the first of them.
    _, again = env.reset(seed=3, options={"drops": 0, "until_flatness": 60, "max_drops": 8})
    assert again["flatness"] == info["flatness"] and again["crumple"] == crumple
    _, plain = env.reset(seed=3, options={"drops": crumple["drops"]})
    assert plain["crumple"] == {"drops": crumple["drops"], "reached": True}


def test_step_before_reset_and_bad_options_raise(small_scene):
    env = clothloop.FlattenEnv(small_scene)
    with pytest.raises(ValueError, match="reset"):
        env.step({"grasp_xy": (0, 0), "direction": (1, 0), "distance": 0.05})
    with pytest.raises(ValueError, match="unknown key 'drop'"):
        env.reset(options={"drop": 2})
    with pytest.raises(ValueError, match="drops"):
        env.reset(options={"drops": -1})
    with pytest.raises(ValueError, match="until_flatness"):
        env.reset(options={"until_flatness": 120})
    with pytest.raises(ValueError, match="max_drops"):
        env.reset(options={"max_drops": 5})
    with pytest.raises(ValueError, match="max_drops"):
        env.reset(options={"drops": 3, "until_flatness": 50, "max_drops": 2})
    with pytest.raises(ValueError, match="reward"):
        clothloop.FlattenEnv(small_scene, reward="speed")
    with pytest.raises(ValueError, match="backend"):
        clothloop.FlattenEnv(small_scene, backend="physx")
    with pytest.raises(ValueError, match="calibration"):
        clothloop.FlattenEnv(small_scene.with_calibration(None))


def test_render_and_video(env, tmp_path):
    obs, info = env.reset(seed=2)
    frame = env.render()
    assert np.array_equal(frame, obs["rgb"])
    path = tmp_path / "env.mp4"
    env.start_video(path)
    env.step(pull_towards_outside(info))
    env.stop_video()
    assert path.stat().st_size > 1000


def test_a_restored_state_continues_as_the_running_simulator(env):
    # set_state makes the simulator afresh; from a state just taken that changes nothing, so a
    # planner may branch from any point of an episode and replay the episode itself.
    _, info = env.reset(seed=4)
    action = pull_towards_outside(info)
    state = env.get_state()
    running = env.step(action)
    env.set_state(state)
    restored = env.step(action)
    for key in running[0]:
        assert np.array_equal(running[0][key], restored[0][key])


def test_resets_do_not_leak(env):
    def resident_mb():
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * 4096 / 1e6

    for seed in range(20):  # warm up allocator pools and caches
        env.reset(seed=seed, options={"drops": 0})
    before = resident_mb()
    for seed in range(200):
        env.reset(seed=seed, options={"drops": 0})
    assert resident_mb() - before < 5.0


@pytest.mark.parametrize("mode", ["threads", "processes"])
def test_vector_env_equals_sequential_envs(small_scene, mode):
    actions = [np.array([0.05, 0.0, 1.0, 0.0, 0.04]), np.array([-0.05, 0.02, 0.0, -1.0, 0.03])]
    vector = clothloop.VectorEnv(2, small_scene, mode=mode, max_steps=3)
    try:
        obs, infos = vector.reset(seed=21)
        assert obs["depth"].shape == (2, 120, 160) and len(infos) == 2
        step = vector.step(actions)
        with pytest.raises(clothloop.InputError, match="off the table"):  # raised in a worker
            vector.step([actions[0], np.array([9.0, 0.0, 1.0, 0.0, 0.04])])
    finally:
        vector.close()
    for i in range(2):
        env = clothloop.FlattenEnv(small_scene, max_steps=3)
        single_obs, _ = env.reset(seed=21 + i)
        assert np.array_equal(obs["depth"][i], single_obs["depth"])
        single = env.step(actions[i])
        for key in single[0]:
            assert np.array_equal(step[0][key][i], single[0][key])
        assert step[1][i] == single[1] and step[4][i]["flatness"] == single[4]["flatness"]
    with pytest.raises(ValueError, match="seeds"):
        clothloop.VectorEnv(1, small_scene).reset(seed=[1, 2])


@pytest.mark.parametrize("mode", ["threads", "processes"])
def test_vector_env_send_and_recv_return_each_environments_own_steps(small_scene, mode):
    actions = [np.array([0.05, 0.0, 1.0, 0.0, 0.04]), np.array([-0.05, 0.02, 0.0, -1.0, 0.03])]
    vector = clothloop.VectorEnv(2, small_scene, mode=mode, max_steps=3)
    try:
        vector.reset(seed=31)
        vector.send(actions)
        first = {}
        for _ in range(2):  # in the order they finish
            ids, obs, rewards, _, _, infos = vector.recv()
            first[int(ids[0])] = (obs["depth"][0], rewards[0], infos[0]["steps"])
        vector.send([actions[0]], env_ids=[1])  # environment 1 alone takes a second step
        with pytest.raises(ValueError, match="sent and not received"):
            vector.send([actions[0]], env_ids=[1])
        with pytest.raises(RuntimeError, match="not received"):
            vector.step(actions)
        ids, obs, *_ = vector.recv(batch_size=1)
        second = obs["depth"][0]
        with pytest.raises(ValueError, match="in flight"):
            vector.recv()
    finally:
        vector.close()
    assert ids.tolist() == [1] and sorted(first) == [0, 1]
    for i in range(2):
        env = clothloop.FlattenEnv(small_scene, max_steps=3)
        env.reset(seed=31 + i)
        single_obs, single_reward, *_ = env.step(actions[i])
        assert np.array_equal(first[i][0], single_obs["depth"]) and first[i][1] == single_reward
        assert first[i][2] == 1
    second_single, *_ = env.step(actions[0])  # environment 1's second step, sequentially
    assert np.array_equal(second, second_single["depth"])


def test_vector_env_rejects_a_bad_mode_and_raises_a_workers_bad_arguments(small_scene):
    with pytest.raises(ValueError, match="mode"):
        clothloop.VectorEnv(2, small_scene, mode="fibres")
    vector = clothloop.VectorEnv(2, small_scene, backend="abacus")  # made, and refused, in the workers
    try:
        with pytest.raises(clothloop.InputError, match="backend"):
            vector.reset(seed=1)
    finally:
        vector.close()


@pytest.mark.parametrize("mode", ["threads", "processes"])
def test_vector_env_autoreset_starts_the_next_episode_as_a_sequential_reset_would(small_scene, mode):
    # max_steps=1: every step ends an episode (truncated, if not terminated), so each
    # environment resets itself.
    actions = [np.array([0.0, 0.0, 1.0, 0.0, 0.04]), np.array([0.02, 0.0, 0.0, 1.0, 0.03])]
    vector = clothloop.VectorEnv(2, small_scene, mode=mode, autoreset=True, max_steps=1)
    try:
        vector.reset(seed=5, options={"drops": 1})
        obs, _, terminated, truncated, infos = vector.step(actions)
    finally:
        vector.close()
    assert (terminated | truncated).all()
    for i in range(2):
        env = clothloop.FlattenEnv(small_scene, max_steps=1)
        env.reset(seed=5 + i, options={"drops": 1})
        last_obs, _, _, _, last_info = env.step(actions[i])
        next_obs, next_info = env.reset(options={"drops": 1})
        assert np.array_equal(infos[i]["final_observation"]["depth"], last_obs["depth"])
        assert infos[i]["final_info"]["flatness"] == last_info["flatness"]
        assert np.array_equal(obs["depth"][i], next_obs["depth"])
        assert infos[i]["steps"] == 0 and infos[i]["seed"] == next_info["seed"]


def test_a_blown_up_cloth_raises_simulation_error_and_reset_recovers(small_scene):
    # A 1000 N push on a 5 mm grasp of a 0.1 kg cloth blows it up at once (the simulator's own check).
    scene = small_scene.with_overrides({"planner": {"mode": "force", "force_max": 1000}, "gripper.radius": 0.005})
    env = clothloop.FlattenEnv(scene)
    env.reset(seed=1, options={"drops": 0})
    with pytest.raises(clothloop.SimulationError):
        env.step({"grasp_xy": (0.0, 0.0), "direction": (0, 1), "distance": 0.05, "force": 1000.0})
    with pytest.raises(ValueError, match="reset"):
        env.step({"grasp_xy": (0.0, 0.0), "direction": (0, 1), "distance": 0.05})
    _, info = env.reset(seed=1, options={"drops": 0})
    assert info["steps"] == 0 and info["flatness"]["coverage"]["raw"] == pytest.approx(1.0, abs=0.03)
