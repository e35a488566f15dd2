"""A second RL library builds every task: TorchRL's GymEnv (which first passes ``frameskip`` and
retries without it on Python's standard TypeError wording) and its spec checker."""

from __future__ import annotations

import gymnasium as gym
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)

torchrl_envs = pytest.importorskip("torchrl.envs")
check_env_specs = pytest.importorskip("torchrl.envs.utils").check_env_specs

IDS = sorted(i for i in gym.registry if i.startswith("TactoFind/"))


@pytest.mark.parametrize("control", ["primitive", "joint"])
@pytest.mark.parametrize("env_id", IDS)
def test_torchrl_gymenv_builds_and_checks_every_task(env_id, control):
    env = torchrl_envs.GymEnv(env_id, control=control)
    check_env_specs(env, seed=0)
    env.close()
