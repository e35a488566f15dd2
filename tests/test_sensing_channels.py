"""Every touch channel an agent receives is a reading of the sensing model, in every scenario and
both control modes: no contact area without a reported contact, and false contacts that look
like real ones."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.world.scenarios import SCENARIOS
from tactofind_policies import scripted_policy

FAST = dict(object_set="primitives", num_objects=3)  # the clutter scenarios ask for 6


def _no_area_without_contact(obs) -> bool:
    return not obs["contact_area"][obs["contact"] == 0].any()


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_primitive_readings_report_area_only_with_contact(scenario):
    env = gym.make("TactoFind/Identify-v1", scenario=scenario, **FAST)
    policy = scripted_policy(env)
    obs, _ = env.reset(seed=3)
    touched = 0
    for _ in range(12):
        assert _no_area_without_contact(obs)
        touched += int(obs["contact"].any())
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert touched > 0  # the taps touched something, so the check saw contacts
    env.close()


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_joint_readings_report_area_only_with_contact(scenario):
    env = gym.make("TactoFind/Grasp-v1", control="joint", scenario=scenario, **FAST)
    obs, _ = env.reset(seed=0)
    down = np.zeros(env.action_space.shape, np.float32)
    down[2] = -1.0  # the mount straight down onto the candidate
    touched = 0
    for _ in range(60):
        obs, _, terminated, truncated, _ = env.step(down)
        assert _no_area_without_contact(obs)
        touched += int(obs["contact"].any())
        if terminated or truncated:
            break
    assert touched > 0
    env.close()


def test_false_contacts_report_an_area_and_stop_probes():
    """Every reading a false contact: each probe stops at once, and every tip it reports
    carries an area, as a real touch's does."""
    env = gym.make("TactoFind/Localize-v1", false_contact_rate=1.0, **FAST)
    obs, _ = env.reset(seed=0)
    for action in (0, 7, 40):
        obs, _, _, _, _ = env.step(action)
        assert obs["contact"].all() and (obs["contact_area"] > 0).all()
    env.close()
