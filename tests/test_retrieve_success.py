"""Retrieve's success is the target lifted and held, whatever the objects' indices (issue 40)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.components.grasp_check import held_object
from tactofind_envs.world.base import GraspResult

ENV_ID = "TactoFind/Retrieve-v1"


def test_held_object_prefers_the_target_over_a_lower_index():
    lifted = np.array([True, False, True])
    assert held_object(lifted, prefer=2) == 2
    assert held_object(lifted, prefer=1) == 0  # the target stayed down: a failure
    assert held_object(np.zeros(3, bool), prefer=0) is None


def grasp_lifting(env, lifted):
    """Stub the world's grasp: these objects come up and are held."""
    def grasp(center, level, rest_heights=None):
        return GraspResult(True, np.ones(3, bool), np.full(3, 0.05), np.array(lifted), 0.0)
    env.unwrapped.world.grasp = grasp


@pytest.mark.parametrize(("lifted", "success", "grasped", "others"), [
    ([True, True, False], True, 1, 1),  # target 1 lifted with object 0 (a lower index)
    ([False, True, False], True, 1, 0),  # the target alone
    ([True, False, True], False, 0, 2),  # two others, not the target
])
def test_target_with_the_higher_index_lifted_with_a_neighbour(lifted, success, grasped, others):
    env = gym.make(ENV_ID, fidelity="kinematic")
    try:
        base = env.unwrapped
        env.reset(seed=3, options={"target_index": 1})
        grasp_lifting(env, lifted)
        env.step(base.action_layout.encode("cluster"))
        _, reward, terminated, _, info = env.step(base.action_layout.encode("grasp", 0, 0))
    finally:
        env.close()
    assert terminated and info["target_index"] == 1
    assert info["is_success"] is success and info["grasped_index"] == grasped
    assert info["others_lifted"] == others
    assert info["reward_success"] == (1.0 if success else 0.0)


def test_joint_hold_counts_the_target_whatever_its_index():
    env = gym.make(ENV_ID, control="joint")
    try:
        base = env.unwrapped
        env.reset(seed=0, options={"target_index": 2})
        check = base.check
        heights = check.rest_heights.copy()
        lift = np.where(np.arange(len(heights)) >= 1, 0.2, 0.0)  # objects 1 and 2 up
        base.world.object_positions = lambda: np.c_[np.zeros((len(heights), 2)), heights + lift]
        assert check.held(base.world, 0.0, prefer=2) is None
        assert check.held(base.world, 1.0, prefer=2) == 2
        assert check.held(base.world, 1.0) == 1
    finally:
        env.close()
