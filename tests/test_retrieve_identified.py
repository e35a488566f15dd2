"""Retrieve-v1's ``identified``: the grasped candidate is the target (the candidates' one-to-one
matching to the objects), not merely a candidate near it (``grasped_near_target``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.metrics import SUCCESS_RADIUS, matched_objects


def test_two_candidates_near_the_target_stand_for_different_objects():
    truth = np.array([[0.0, 0.0, 0.05], [0.09, 0.0, 0.05], [-0.2, 0.2, 0.05]])
    centers = np.array([[0.01, 0.0], [0.05, 0.0], [-0.2, 0.19]])
    assert (np.linalg.norm(centers[:2] - truth[0, :2], axis=1) <= SUCCESS_RADIUS).all()
    assert matched_objects(centers, truth).tolist() == [0, 1, 2]  # only candidate 0 is object 0
    # more candidates than objects: the one left over stands for none
    extra = np.vstack([centers, [[0.3, 0.3]]])
    assert matched_objects(extra, truth).tolist() == [0, 1, 2, -1]


def test_identified_follows_the_matching_and_the_distance_test_is_kept():
    env = gym.make("TactoFind/Retrieve-v1", fidelity="kinematic")
    base = env.unwrapped
    seen = set()
    try:
        for seed in range(4):
            for j in range(base.num_objects):
                env.reset(seed=seed)
                env.step(base.action_layout.encode("cluster"))
                truth = base.world.object_positions()
                centers = np.array([b.center for b in base.taps.buffers[:base.num_candidates]])
                chosen = int(matched_objects(centers, truth)[j])
                near = np.linalg.norm(centers[j] - truth[base.target_index, :2]) <= SUCCESS_RADIUS
                _, _, terminated, _, info = env.step(base.action_layout.encode("grasp", j, 0))
                assert terminated
                assert info["identified"] is (chosen == base.target_index), (seed, j)
                assert info["grasped_near_target"] is bool(near), (seed, j)
                assert info["localized_and_identified"] is (info["localized"] and info["identified"])
                seen.add(info["identified"])
    finally:
        env.close()
    assert seen == {True, False}  # the grasps covered the target's candidate and others
