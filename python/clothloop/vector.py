"""VectorEnv: n FlattenEnvs stepped in parallel, one worker process each.

Processes, not threads: Bullet's soft bodies are not thread-safe (docs/design.md, the reason
`bench` runs one episode per process). Workers are started with "spawn", so none inherits the
parent's OSMesa or Bullet state; each builds its own FlattenEnv from the pickled scene, and an
environment's results depend only on its seed and actions, so VectorEnv(n) gives exactly what
n sequential FlattenEnvs give.
"""
import multiprocessing

import numpy as np


def _strip(info):
    # A Perception wraps C++ images and is not sent between processes; plan on the worker's side
    # is not offered, the wrinkles and flatness are in the info.
    info = dict(info)
    info.pop("perception", None)
    return info


def _worker(connection, scene, kwargs, autoreset):
    from clothloop import FlattenEnv  # in the worker process

    env = FlattenEnv(scene, **kwargs)
    reset_options = None  # the options of the last explicit reset, reused by an automatic one
    while True:
        command, argument = connection.recv()
        try:
            if command == "reset":
                seed, reset_options = argument
                obs, info = env.reset(seed=seed, options=reset_options)
                result = (obs, _strip(info))
            elif command == "step":
                obs, reward, terminated, truncated, info = env.step(argument)
                info = _strip(info)
                if autoreset and (terminated or truncated):
                    # Gymnasium's convention: the episode's last observation and info go in
                    # the info of the first observation of the next episode.
                    final_obs, final_info = obs, info
                    obs, info = env.reset(seed=None, options=reset_options)
                    info = _strip(info)
                    info["final_observation"], info["final_info"] = final_obs, final_info
                result = (obs, reward, terminated, truncated, info)
            elif command == "close":
                env.close()
                connection.send(("ok", None))
                return
            else:
                raise ValueError(f"unknown command {command!r}")
            connection.send(("ok", result))
        except Exception as error:  # sent back and raised in the parent
            connection.send(("error", error))


class VectorEnv:
    """n FlattenEnv(scene, **kwargs) in worker processes.

    reset(seed=None, options=None): seed an int (environment i gets seed + i), a list of n seeds,
    or None; options one dict for all or a list of n. step(actions): n actions. Both return the
    observations stacked along a first axis of length n (obs["depth"] is (n, H, W)), rewards,
    terminated and truncated as arrays of n, and a list of n info dicts (without "perception").
    autoreset=False: call reset() when an environment is done. autoreset=True: an environment
    whose step ends its episode (terminated or truncated) is reset at once, with seed None (its
    next seed) and the options of its last reset(); the step returns the new episode's first
    observation, and its info holds the finished episode's last one in "final_observation" and
    "final_info" (Gymnasium's convention).
    """

    def __init__(self, n, scene=None, autoreset=False, **kwargs):
        from clothloop import Scene

        if not isinstance(n, int) or n < 1:
            raise ValueError(f"n: must be a whole number ≥ 1, not {n!r}")
        scene = scene if scene is not None else Scene.default()
        context = multiprocessing.get_context("spawn")
        self.num_envs = n
        self._connections, self._processes = [], []
        for _ in range(n):
            parent, child = context.Pipe()
            process = context.Process(target=_worker, args=(child, scene, kwargs, bool(autoreset)), daemon=True)
            process.start()
            child.close()
            self._connections.append(parent)
            self._processes.append(process)

    def _call(self, command, arguments):
        for connection, argument in zip(self._connections, arguments):
            connection.send((command, argument))
        results = [connection.recv() for connection in self._connections]
        for status, value in results:
            if status == "error":
                raise value
        return [value for _, value in results]

    @staticmethod
    def _stack(observations):
        return {key: np.stack([obs[key] for obs in observations]) for key in observations[0]}

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        seeds = [None] * n if seed is None else [seed + i for i in range(n)] if isinstance(seed, int) else list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed: needs {n} seeds, not {len(seeds)}")
        all_options = options if isinstance(options, (list, tuple)) else [options] * n
        results = self._call("reset", list(zip(seeds, all_options)))
        return self._stack([obs for obs, _ in results]), [info for _, info in results]

    def step(self, actions):
        if len(actions) != self.num_envs:
            raise ValueError(f"actions: needs {self.num_envs} actions, not {len(actions)}")
        results = self._call("step", list(actions))
        obs, rewards, terminated, truncated, infos = zip(*results)
        return (self._stack(obs), np.array(rewards), np.array(terminated), np.array(truncated), list(infos))

    def close(self):
        if not self._processes:
            return
        try:
            self._call("close", [None] * self.num_envs)
        finally:
            for process in self._processes:
                process.join(timeout=10)
            self._processes, self._connections = [], []

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
