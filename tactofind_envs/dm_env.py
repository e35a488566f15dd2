"""dm_env interface: any TactoFind task as a ``dm_env.Environment`` (dm_control / acme users).

``load(task_id, **kwargs)`` makes the Gymnasium env with ``gym.make`` (the env truncates itself
at its control mode's time limit) and wraps it:

- ``observation_spec()``: a dict of ``specs.BoundedArray``, one per observation key (a flat
  ``Box`` observation becomes the single key ``"observation"``), bounds and dtype of the
  Gymnasium space.
- ``action_spec()``: ``specs.DiscreteArray`` for a ``Discrete`` action space (primitive control),
  ``specs.BoundedArray`` for a ``Box`` (joint control).
- ``reset()`` returns ``dm_env.restart``; ``step()`` returns ``dm_env.transition`` (discount 1.0)
  mid-episode, ``dm_env.termination`` (discount 0.0) when the task ends, ``dm_env.truncation``
  (discount 1.0) on the time limit or a physics error. A ``step`` after the last one (or on a
  fresh environment) resets and returns the FIRST step, as dm_env requires.
- ``last_info`` holds the Gymnasium ``info`` of the latest step (metrics, ``is_success``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import tactofind_envs  # noqa: F401  (registers the task ids)
from tactofind_envs.extras import import_extra

dm_env = import_extra("dm_env", "dm")
specs = import_extra("dm_env.specs", "dm")

FLAT_KEY = "observation"


def _box_spec(space: spaces.Box, name: str) -> specs.BoundedArray:
    return specs.BoundedArray(
        shape=space.shape, dtype=space.dtype, minimum=space.low, maximum=space.high, name=name
    )


class GymnasiumDmEnv(dm_env.Environment):
    """A Gymnasium env seen through the dm_env interface (see the module docstring)."""

    def __init__(self, env: gym.Env, seed: int | None = None):
        self._env = env
        self._seed = seed
        self._needs_reset = True
        self.last_info: dict[str, Any] = {}
        obs_space = env.observation_space
        if isinstance(obs_space, spaces.Dict):
            self._flat = False
            self._obs_spec = {}
            for key, sub in obs_space.spaces.items():
                if not isinstance(sub, spaces.Box):
                    raise TypeError(f"observation key {key!r}: only Box entries are supported")
                self._obs_spec[key] = _box_spec(sub, key)
        elif isinstance(obs_space, spaces.Box):
            self._flat = True
            self._obs_spec = {FLAT_KEY: _box_spec(obs_space, FLAT_KEY)}
        else:
            raise TypeError(f"unsupported observation space {obs_space}")
        act_space = env.action_space
        if isinstance(act_space, spaces.Discrete):
            if int(act_space.start) != 0:
                raise TypeError("Discrete action spaces must start at 0")
            self._action_spec = specs.DiscreteArray(int(act_space.n), dtype=np.int64, name="action")
        elif isinstance(act_space, spaces.Box):
            self._action_spec = _box_spec(act_space, "action")
        else:
            raise TypeError(f"unsupported action space {act_space}")

    @property
    def gym_env(self) -> gym.Env:
        return self._env

    def _convert(self, obs) -> dict[str, np.ndarray]:
        if self._flat:
            obs = {FLAT_KEY: obs}
        return {k: np.asarray(obs[k], dtype=spec.dtype) for k, spec in self._obs_spec.items()}

    def reset(self) -> dm_env.TimeStep:
        seed, self._seed = self._seed, None  # seed the first reset only, then continue the stream
        obs, info = self._env.reset(seed=seed)
        self.last_info = info
        self._needs_reset = False
        return dm_env.restart(self._convert(obs))

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        if isinstance(self._action_spec, specs.DiscreteArray):
            action = int(np.asarray(action).reshape(-1)[0])
        else:
            action = np.asarray(action, dtype=self._action_spec.dtype)
        obs, reward, terminated, truncated, info = self._env.step(action)
        self.last_info = info
        observation = self._convert(obs)
        reward = float(reward)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(reward, observation)
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation, discount=1.0)

    def observation_spec(self) -> dict[str, specs.BoundedArray]:
        return dict(self._obs_spec)

    def action_spec(self):
        return self._action_spec

    def close(self) -> None:
        self._env.close()


def load(task_id: str, seed: int | None = None, **kwargs) -> GymnasiumDmEnv:
    """Make ``task_id`` with ``gym.make(task_id, **kwargs)`` and wrap it as a dm_env.Environment;
    ``seed`` seeds the first reset (later resets continue the env's generator)."""
    return GymnasiumDmEnv(gym.make(task_id, **kwargs), seed=seed)
