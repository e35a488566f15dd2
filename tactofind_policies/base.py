"""Scripted policies with Stable-Baselines3's predict() interface.

A policy reads observations only. SB3's evaluate_policy hands it batched observations (one row
per vectorized env) and ``episode_start`` flags; a plain loop hands it one observation. Both
work: the policy keeps one state object per env row and resets it at episode starts.
"""

from __future__ import annotations

import numpy as np


class ScriptedPolicy:
    """Subclasses implement ``new_state()`` and ``act(obs, state) -> int``."""

    def __init__(self):
        self._states: list = []

    def new_state(self):
        return {}

    def act(self, obs: dict, state) -> int:
        raise NotImplementedError

    def reset(self) -> None:
        self._states = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batched = np.asarray(observation["joints"]).ndim == 2
        rows = len(observation["joints"]) if batched else 1
        while len(self._states) < rows:
            self._states.append(self.new_state())
        if episode_start is not None:
            for i, start in enumerate(np.atleast_1d(episode_start)):
                if start:
                    self._states[i] = self.new_state()
        actions = []
        for i in range(rows):
            obs = {k: np.asarray(v)[i] if batched else np.asarray(v) for k, v in observation.items()}
            actions.append(self.act(obs, self._states[i]))
        return (np.array(actions) if batched else actions[0]), state


def run_episode(env, policy, seed: int | None = None, options: dict | None = None,
                final_obs: bool = False):
    """One episode of ``policy`` on ``env``; returns (last info, number of steps), and with
    ``final_obs`` the last observation too."""
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    steps = 0
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            return (info, steps, obs) if final_obs else (info, steps)
