"""VectorEnv: n FlattenEnvs stepped in parallel, one worker thread (default) or process each.

Threads (mode="threads"): each environment lives in a thread of its own, is made there and only
ever used there (its OSMesa context is current in that thread alone). FlattenEnv.step and reset
release the GIL, so the simulation, rendering and perception of the n environments run on the
cores at once; only the NumPy/dict conversion of each result holds the GIL. One Bullet world per
thread is what the look-ahead planner does too (docs/flattening.md "Threads"): measured
bit-identical to one thread, and tested here against sequential environments.

Processes (mode="processes"): each environment in a worker process started with "spawn", for a
user who wants the environments isolated (a crash in one does not take the others); every step
then pays a pickled round trip, and "perception" is dropped from the infos (it wraps C++ images).

Either way an environment's results depend only on its seed and actions, so VectorEnv(n) gives
exactly what n sequential FlattenEnvs give.
"""
import multiprocessing
import multiprocessing.connection
import queue
import threading

import numpy as np


def _strip(info):
    # A Perception wraps C++ images and is not sent between processes; the wrinkles and flatness
    # are in the info.
    info = dict(info)
    info.pop("perception", None)
    return info


class _Episodes:
    """One environment's side of the protocol: runs a command on its FlattenEnv, autoreset included."""

    def __init__(self, env, autoreset, clean_info):
        self.env, self.autoreset, self.clean_info = env, autoreset, clean_info
        self.reset_options = None  # the options of the last explicit reset, reused by an automatic one

    def run(self, command, argument):
        if command == "reset":
            seed, self.reset_options = argument
            obs, info = self.env.reset(seed=seed, options=self.reset_options)
            return obs, self.clean_info(info)
        if command == "step":
            obs, reward, terminated, truncated, info = self.env.step(argument)
            info = self.clean_info(info)
            if self.autoreset and (terminated or truncated):
                # Gymnasium's convention: the episode's last observation and info go in the info
                # of the first observation of the next episode.
                final_obs, final_info = obs, info
                obs, info = self.env.reset(seed=None, options=self.reset_options)
                info = self.clean_info(info)
                info["final_observation"], info["final_info"] = final_obs, final_info
            return obs, reward, terminated, truncated, info
        raise ValueError(f"unknown command {command!r}")


def _serve(receive, send, scene, kwargs, autoreset, clean_info):
    """A worker's loop: make the env here, then answer commands until "close"."""
    from clothloop import FlattenEnv  # imported in the worker (a spawned process has not yet)

    try:
        env = FlattenEnv(scene, **kwargs)
    except Exception as error:  # bad arguments: raised in the parent by its first call
        env = None
        failure = error
    episodes = _Episodes(env, autoreset, clean_info) if env is not None else None
    while True:
        command, argument = receive()
        if command == "close":
            if env is not None:
                env.close()
            send(("ok", None))
            return
        try:
            if episodes is None:
                raise failure
            send(("ok", episodes.run(command, argument)))
        except Exception as error:
            send(("error", error))


class _ThreadWorkers:
    """n environments, each in a thread of its own; results come back on one queue."""

    def __init__(self, n, scene, kwargs, autoreset):
        self._results = queue.SimpleQueue()  # (index, status, value)
        self._commands = [queue.SimpleQueue() for _ in range(n)]
        self._threads = []
        for i, commands in enumerate(self._commands):
            def answer(message, i=i):
                self._results.put((i, *message))

            thread = threading.Thread(target=_serve, args=(commands.get, answer, scene, kwargs, autoreset, dict),
                                      daemon=True)
            thread.start()
            self._threads.append(thread)

    def send(self, i, message):
        self._commands[i].put(message)

    def receive_any(self, pending):
        return self._results.get()  # only pending workers answer

    def join(self, timeout):
        for thread in self._threads:
            thread.join(timeout)


def _process_main(connection, scene, kwargs, autoreset):
    _serve(connection.recv, connection.send, scene, kwargs, autoreset, _strip)


class _ProcessWorkers:
    """n environments, each in a worker process started with "spawn", talking over a pipe."""

    def __init__(self, n, scene, kwargs, autoreset):
        context = multiprocessing.get_context("spawn")
        self._connections, self._processes = [], []
        for _ in range(n):
            parent, child = context.Pipe()
            process = context.Process(target=_process_main, args=(child, scene, kwargs, autoreset), daemon=True)
            process.start()
            child.close()
            self._connections.append(parent)
            self._processes.append(process)

    def send(self, i, message):
        self._connections[i].send(message)

    def receive_any(self, pending):
        ready = multiprocessing.connection.wait([self._connections[i] for i in sorted(pending)])
        i = self._connections.index(ready[0])
        return (i, *self._connections[i].recv())

    def join(self, timeout):
        for process in self._processes:
            process.join(timeout)


class VectorEnv:
    """n FlattenEnv(scene, **kwargs), each in a worker thread (mode="threads") or process.

    reset(seed=None, options=None): seed an int (environment i gets seed + i), a list of n seeds,
    or None; options one dict for all or a list of n. step(actions): n actions. Both return the
    observations stacked along a first axis of length n (obs["depth"] is (n, H, W)), rewards,
    terminated and truncated as arrays of n, and a list of n info dicts ("perception" only with
    threads). autoreset=False: call reset() when an environment is done. autoreset=True: an
    environment whose step ends its episode (terminated or truncated) is reset at once, with seed
    None (its next seed) and the options of its last reset(); the step returns the new episode's
    first observation, and its info holds the finished episode's last one in "final_observation"
    and "final_info" (Gymnasium's convention). A worker's exception is raised here.

    Asynchronous use (EnvPool's send/recv): step() waits for the slowest environment of the
    batch; send(actions, env_ids) starts steps and recv(batch_size) returns the first
    batch_size environments to finish, with their ids, so no core waits for another's settle.
    """

    MODES = {"threads": _ThreadWorkers, "processes": _ProcessWorkers}

    def __init__(self, n, scene=None, autoreset=False, mode="threads", **kwargs):
        from clothloop import Scene

        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ValueError(f"n: must be a whole number ≥ 1, not {n!r}")
        if mode not in self.MODES:
            raise ValueError(f"mode: must be one of {', '.join(self.MODES)}, not {mode!r}")
        scene = scene if scene is not None else Scene.default()
        self.num_envs, self.mode = n, mode
        self._pending = set()  # environments sent a command whose answer recv() has not returned
        self._workers = self.MODES[mode](n, scene, kwargs, bool(autoreset))

    def _send(self, command, env_ids, arguments):
        for i, argument in zip(env_ids, arguments):
            self._workers.send(i, (command, argument))
            self._pending.add(i)

    def _receive(self, count):
        """The first `count` answers, as (index, value); a worker's error is raised once all are in."""
        answers = []
        while len(answers) < count:
            i, status, value = self._workers.receive_any(self._pending)
            self._pending.discard(i)
            answers.append((i, status, value))
        for _, status, value in answers:
            if status == "error":
                raise value
        return [(i, value) for i, _, value in answers]

    def _call(self, command, arguments):
        if self._pending:
            raise RuntimeError(f"{command}: environments {sorted(self._pending)} have steps sent and not received")
        self._send(command, range(self.num_envs), arguments)
        return [value for _, value in sorted(self._receive(self.num_envs), key=lambda answer: answer[0])]

    @staticmethod
    def _stack(observations):
        return {key: np.stack([obs[key] for obs in observations]) for key in observations[0]}

    def _check_ids(self, env_ids):
        ids = list(range(self.num_envs)) if env_ids is None else [int(i) for i in env_ids]
        for i in ids:
            if not 0 <= i < self.num_envs:
                raise ValueError(f"env_ids: {i} is not an environment (0 to {self.num_envs - 1})")
            if i in self._pending:
                raise ValueError(f"env_ids: environment {i} has a step sent and not received")
        if len(set(ids)) != len(ids):
            raise ValueError("env_ids: an environment is named twice")
        return ids

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        seeds = [None] * n if seed is None else [seed + i for i in range(n)] if isinstance(seed, int) else list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed: needs {n} seeds, not {len(seeds)}")
        all_options = options if isinstance(options, (list, tuple)) else [options] * n
        if len(all_options) != n:
            raise ValueError(f"options: needs {n} dicts, not {len(all_options)}")
        results = self._call("reset", list(zip(seeds, all_options)))
        return self._stack([obs for obs, _ in results]), [info for _, info in results]

    def step(self, actions):
        if len(actions) != self.num_envs:
            raise ValueError(f"actions: needs {self.num_envs} actions, not {len(actions)}")
        return self._batch(self._call("step", list(actions)))

    def send(self, actions, env_ids=None):
        """Starts one step of each environment in env_ids (default: all) with its action; returns at once."""
        ids = self._check_ids(env_ids)
        if len(actions) != len(ids):
            raise ValueError(f"actions: needs {len(ids)} actions, not {len(actions)}")
        self._send("step", ids, list(actions))

    def recv(self, batch_size=1):
        """Waits for the first batch_size sent steps to finish: (env_ids, obs, rewards, terminated,
        truncated, infos), in the order they finished (each environment's results do not depend on
        that order)."""
        if not 1 <= batch_size <= len(self._pending):
            raise ValueError(f"batch_size: {batch_size}, but {len(self._pending)} steps are in flight")
        answers = self._receive(batch_size)
        return (np.array([i for i, _ in answers]), *self._batch([value for _, value in answers]))

    def _batch(self, results):
        obs, rewards, terminated, truncated, infos = zip(*results)
        return (self._stack(obs), np.array(rewards), np.array(terminated), np.array(truncated), list(infos))

    def close(self):
        if self._workers is None:
            return
        try:
            if self._pending:  # let the steps in flight end, so every worker hears "close"
                self._receive(len(self._pending))
        except Exception:
            pass
        try:
            self._call("close", [None] * self.num_envs)
        finally:
            self._workers.join(timeout=10)
            self._workers = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
