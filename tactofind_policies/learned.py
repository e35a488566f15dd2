"""Shipped learned agents behind the same ``predict()`` as the scripted policies.

``learned_policy(task_id, control="primitive")`` loads the agent shipped for that task
(``tactofind_policies/agents/<task>_<control>.zip``, trained by ``tactofind bench rl``; its
``.json`` beside it says how: algorithm, steps, seeds, fidelity, commit) and returns an object
with Stable-Baselines3's ``predict(observation, state, episode_start, deterministic)``, so
``evaluate_policy`` scores learned and scripted policies with the same code. Like the scripted
policies it reads observations only: a MaskablePPO agent gets its action mask from the
observation (a probed cell is not probed again), never from the simulator.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

AGENTS_DIR = Path(__file__).with_name("agents")


def agent_path(task_id: str, control: str = "primitive") -> Path:
    task = task_id.split("/")[-1].split("-")[0].lower()
    return AGENTS_DIR / f"{task}_{control}.zip"


def shipped_agents() -> list[str]:
    """Names of the shipped agents (``<task>_<control>``)."""
    return sorted(p.stem for p in AGENTS_DIR.glob("*.zip"))


def observation_mask(obs: dict, n_actions: int) -> np.ndarray | None:
    """The action mask an observation implies, where it implies one: Localize-v0's unprobed
    cells and its done action (``probed`` then one more action). None otherwise (every action
    is valid; invalid macro actions are cheap no-ops)."""
    probed = obs.get("probed")
    if probed is None or np.shape(probed)[-1] + 1 != n_actions:
        return None
    probed = np.asarray(probed) > 0.5
    done = np.ones(probed.shape[:-1] + (1,), bool)
    return np.concatenate([~probed, done], axis=-1)


class LearnedPolicy:
    """A trained SB3 model with the scripted policies' ``predict()`` (see the module)."""

    def __init__(self, model, info: dict):
        self.model = model
        self.info = info
        self.masked = type(model).__name__ == "MaskablePPO"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if not self.masked:
            return self.model.predict(observation, state, episode_start, deterministic)
        mask = observation_mask(observation, int(self.model.action_space.n))
        return self.model.predict(observation, state, episode_start, deterministic,
                                  action_masks=mask)


def learned_policy(task_id: str, control: str = "primitive") -> LearnedPolicy:
    """The shipped agent for ``task_id`` in ``control``; a FileNotFoundError names what is
    shipped when there is none."""
    path = agent_path(task_id, control)
    if not path.exists():
        raise FileNotFoundError(
            f"no learned agent shipped for {task_id!r} with control={control!r} (looked for "
            f"{path.name}); shipped: {shipped_agents() or 'none'}")
    info = json.loads(path.with_suffix(".json").read_text())
    if info["algo"] == "maskable_ppo":
        from sb3_contrib import MaskablePPO as algo
    elif info["algo"] == "sac":
        from stable_baselines3 import SAC as algo
    else:
        from stable_baselines3 import PPO as algo
    return LearnedPolicy(algo.load(path, device="cpu"), info)
