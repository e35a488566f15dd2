"""What a learned Identify agent observes: taps per level and each candidate's similarity."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind_envs.world.tapping import MAX_LEVELS
from tactofind_policies.encoder import RadialHistogramMatcher
from tactofind_policies.identification import candidate_slots, sequence_from_slots
from tactofind_policies.rl.features import KEY, TouchSimilarity


def _identify(**kw):
    return gym.make("TactoFind/Identify-v1", object_set="primitives", num_objects=3,
                    fidelity="kinematic", **kw)


def test_candidate_taps_count_every_tap_per_level_touching_or_not():
    env = _identify()
    layout = env.unwrapped.action_layout
    obs, _ = env.reset(seed=3)
    assert obs["candidate_taps"].shape == (3 * MAX_LEVELS,)
    for _ in range(2):
        obs, *_ = env.step(layout.encode("tap", 1, 19))  # level 19: above every object
    taps = obs["candidate_taps"].reshape(3, MAX_LEVELS)
    assert taps[1, 19] == 2 and taps.sum() == 2
    assert env.observation_space.contains(obs)
    env.close()


def test_similarity_is_highest_for_the_target_after_tapping_every_candidate():
    env = TouchSimilarity(_identify(), matcher=RadialHistogramMatcher())
    layout = env.unwrapped.action_layout
    obs, _ = env.reset(seed=5)
    assert obs[KEY].tolist() == [0.0, 0.0, 0.0]  # nothing touched yet
    for j in range(3):
        for level in range(4):
            obs, *_ = env.step(layout.encode("tap", j, level))
    assert env.observation_space.contains(obs)
    target = env.unwrapped.target_index
    assert int(np.argmax(obs[KEY])) == target
    matcher = RadialHistogramMatcher()
    z_target = matcher.embed(*sequence_from_slots(obs["target_points"], obs["target_mask"]))
    expected = [np.dot(z_target, matcher.embed(*sequence_from_slots(*candidate_slots(obs, j))))
                for j in range(3)]
    assert obs[KEY] == pytest.approx(expected, abs=1e-6)
    env.close()


def test_similarity_needs_candidates():
    with pytest.raises(ValueError, match="candidate_mask"):
        TouchSimilarity(gym.make("TactoFind/Localize-v1", object_set="primitives"))


def test_joint_grasp_shaping_rewards_reaching_down_to_the_object():
    env = gym.make("TactoFind/Grasp-v1", control="joint", object_set="primitives")
    env.reset(seed=2)
    down = np.zeros(env.action_space.shape, np.float32)
    down[2] = -1.0  # mount z setpoint down
    terms = []
    for _ in range(10):
        _, reward, _, _, info = env.step(down)
        terms.append(info["reward_reach"])
    assert sum(terms) > 0.05  # the tips came closer to the object: positive shaping
    _, _, _, _, info = env.step(-down)  # and moving up is penalized
    assert info["reward_reach"] < 0
    env.close()
