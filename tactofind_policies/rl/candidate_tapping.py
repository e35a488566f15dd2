"""Candidate-level actions for Identify-v1: the agent picks *which* candidate to tap next and
*when* to name one; the paper's tapping rule picks the level.

Identify-v1's primitive space has ``N * 20 + 2N`` actions (a tap per candidate and level,
relocalize, declare). Most taps are useless (levels above an object, the same level twice), so
an agent exploring uniformly spends its episodes on them, and declaring early wins. The scripted
policy's skill is in two decisions only: the order of the candidates and the moment to stop.
``CandidateTapping`` gives an agent exactly those decisions, ``Discrete(2N)``:

| action | meaning (env actions it runs) |
|---|---|
| j < N | tap j at its next level (TapProgress), then relocalize j if the tap touched |
| N + j | declare candidate j |

``action_masks()`` marks taps of a candidate whose tapping is finished invalid. The next level
is a function of the observation (``next_levels``: taps made per level and which touched), so
``tactofind_policies.learned`` maps a trained agent's choice back to env actions on a plain
Identify-v1 (``CandidateActionMapper``) and the same evaluation code scores it.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tactofind_envs import constants as C
from tactofind_envs.components import TapProgress
from tactofind_envs.world.tapping import MAX_LEVELS
from tactofind_policies.rl.config import ACTIONS  # its home: the light config


def next_levels(obs: dict) -> tuple[np.ndarray, np.ndarray]:
    """(N,) int next tap level and (N,) bool finished, per candidate, replaying TapProgress
    over the levels already tapped (``candidate_taps``) and which of them touched
    (``candidate_mask``). Assumes the levels were tapped bottom-up, one tap each, as this
    module's actions do."""
    taps = np.asarray(obs["candidate_taps"]).reshape(-1, MAX_LEVELS)
    touched = np.asarray(obs["candidate_mask"]).reshape(len(taps), MAX_LEVELS,
                                                        C.NUM_FINGERS).max(axis=2) > 0.5
    levels = np.zeros(len(taps), int)
    finished = np.zeros(len(taps), bool)
    for j in range(len(taps)):
        progress = TapProgress()
        while progress.level < MAX_LEVELS and taps[j, progress.level] > 0:
            if progress.after_tap(bool(touched[j, progress.level])):
                finished[j] = True
                break
        levels[j] = min(progress.level, MAX_LEVELS - 1)
    return levels, finished


def candidate_mask(obs: dict) -> np.ndarray:
    """(2N,) bool: taps of unfinished candidates, and every declare."""
    _, finished = next_levels(obs)
    return np.concatenate([~finished, np.ones(len(finished), bool)])


class CandidateActionMapper:
    """Maps candidate-level actions to the env's actions, one env action per call: a tap of
    candidate j is followed by ``relocalize(j)`` on the next call when the tap touched."""

    def __init__(self, layout, num_candidates: int):
        self.layout = layout
        self.n = num_candidates
        self.pending: int | None = None  # candidate to relocalize before the next choice

    def reset(self) -> None:
        self.pending = None

    def follow_up(self, obs: dict) -> int | None:
        """The relocalize owed after the last tap, if it touched (else None)."""
        j, self.pending = self.pending, None
        if j is not None and np.asarray(obs["contact"]).any():
            return self.layout.encode("relocalize", j)
        return None

    def env_action(self, obs: dict, action: int) -> int:
        action = int(action)
        if not 0 <= action < 2 * self.n:
            raise ValueError(f"candidate action {action} is not in 0..{2 * self.n - 1}")
        if action >= self.n:
            return self.layout.encode("declare", action - self.n)
        levels, _ = next_levels(obs)
        self.pending = action
        return self.layout.encode("tap", action, int(levels[action]))


class CandidateTapping(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Identify-v1 with candidate-level actions (see the module); one agent step is a tap and,
    when it touched, the relocalization after it (rewards summed)."""

    def __init__(self, env: gym.Env):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        base = env.unwrapped
        layout = getattr(base, "action_layout", None)
        if layout is None or "declare" not in layout.names:
            raise ValueError("CandidateTapping needs Identify-v1 in primitive control "
                             f"(an action layout with 'declare'); got {env.spec.id if env.spec else env}")
        self.n = int(base.num_objects)
        self.mapper = CandidateActionMapper(layout, self.n)
        self.action_space = spaces.Discrete(2 * self.n)
        self._obs: dict | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.mapper.reset()
        self._obs = obs
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(
            self.mapper.env_action(self._obs, action))
        follow = None if terminated or truncated else self.mapper.follow_up(obs)
        if follow is not None:
            obs, extra, terminated, truncated, info = self.env.step(follow)
            reward += extra
        self._obs = obs
        return obs, reward, terminated, truncated, info

    def action_masks(self) -> np.ndarray:
        return candidate_mask(self._obs)


def wrap_actions(env: gym.Env, task: str, actions: str) -> gym.Env:
    """``actions="candidate"`` wraps Identify-v1 in CandidateTapping; "env" leaves it."""
    if actions not in ACTIONS:
        raise ValueError(f"actions={actions!r} is not one of {ACTIONS}")
    if actions == "env":
        return env
    if task.split("/")[-1] != "Identify-v1":
        raise ValueError(f"actions='candidate' is for Identify-v1 only, not {task!r}")
    return CandidateTapping(env)
