"""Smoke check of a core install (``pip install tactofind``, no extras), run by .ci/run on the
Pythons beside the main one: every registered id builds, passes Gymnasium's env checker and
runs an episode of valid random actions in both control modes; the optional parts fail with an
error naming their extra.

    python tests/smoke_core.py
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.extras import MissingExtraError

STEPS = 6


def _episode(env, rng) -> int:
    env.reset(seed=0)
    for step in range(STEPS):
        if hasattr(env.unwrapped, "action_masks") and env.unwrapped.control == "primitive":
            action = int(rng.choice(np.flatnonzero(env.unwrapped.action_masks())))
        else:
            action = env.action_space.sample()
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return step + 1
    return STEPS


def main() -> int:
    ids = sorted(i for i in gym.registry if i.startswith("TactoFind/"))
    assert len(ids) == 4, ids
    rng = np.random.default_rng(0)
    for env_id in ids:
        for control in ("primitive", "joint"):
            env = gym.make(env_id, control=control)
            env.action_space.seed(0)
            check_env(env.unwrapped, skip_render_check=True)
            print(env_id, control, "checked,", _episode(env, rng), "steps")
            env.close()
    try:
        import tactofind_policies  # noqa: F401
    except MissingExtraError as error:
        assert "tactofind[policies]" in str(error), error
        print("tactofind_policies without its extra:", error)
    else:
        print("tactofind_policies imports (the policies extra is installed)")
    print(f"core smoke check passed on Python {sys.version.split()[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
