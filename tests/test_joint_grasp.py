"""The caging grasp as joint-control setpoint deltas: it lifts, acts on observations only,
stays in the action space, and is what the joint-control warm start clones."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind_policies import scripted_policy
from tactofind_policies.base import run_episode
from tactofind_policies.joint_grasp import JointCagingGraspPolicy


def _joint_env():
    return gym.make("TactoFind/Grasp-v1", control="joint")


def test_the_joint_grasp_lifts_and_holds_a_development_box():
    """Development scene 600,001: the box the primitive grasp lifts from 1.5 cm, lifted and
    held 10 cm up for 1 s by 50 ms setpoint deltas alone, from the Gaussian start this scene
    was chosen with (center 7.6 mm off; the localization start of this seed is 13 mm off and
    the grasp misses: how often that happens is the grasp table's business)."""
    env = gym.make("TactoFind/Grasp-v1", control="joint", candidate_start="noise")
    policy = scripted_policy(env)
    assert isinstance(policy, JointCagingGraspPolicy)
    info, steps = run_episode(env, policy, 600_001)
    assert env.unwrapped.world.objects[0].family == "box"
    assert info["is_success"] and info["lift"] > 0.10, info
    assert steps < 150  # far inside the 300-step limit: no retries were needed


def test_its_actions_are_in_the_space_and_depend_on_the_observation_only():
    env = _joint_env()
    policy = JointCagingGraspPolicy()
    obs, _ = env.reset(seed=600_002)
    seen = []
    for _ in range(60):
        action = policy.act(obs, None)
        assert env.action_space.contains(action)
        assert np.array_equal(action, policy.act({k: v.copy() for k, v in obs.items()}, None))
        seen.append(action)
        obs, *_ = env.step(action)
    seen = np.array(seen)
    assert (seen[:, 2] < 0).any()  # it descended
    assert (seen[:, 5::3] > 0).any()  # and closed the fingers (J1)


def test_high_grasp_variant_cages_higher():
    env = _joint_env()
    obs, _ = env.reset(seed=600_001)
    assert scripted_policy(env, "high_grasp").grasp_z > scripted_policy(env).grasp_z + 0.02


def test_joint_grasp_warm_start_clones_the_mean_action_and_leaves_the_spread_to_ppo():
    import torch

    from tactofind_policies.rl.harness import RLConfig, make_agent, make_vec
    from tactofind_policies.rl.warm_start import agreement, behaviour_clone, teacher_data

    cfg = RLConfig(task="Grasp-v1", algo="ppo", control="joint", steps=64, seeds=(0,),
                   eval_episodes=1, n_envs=1, curve_points=0, warm_start=2, log_dir=None,
                   progress=False, hyperparams={"policy_kwargs": {"log_std_init": -2.0}})
    vec = make_vec(cfg)
    model = make_agent(cfg, vec, seed=0)
    data = teacher_data(cfg, 2, gamma=model.gamma)
    observations, actions, masks, returns, decisive = data
    assert not decisive.any()  # no single setpoint step decides the grasp
    assert masks is None and actions.shape[1] == 13 and len(returns) == len(actions)
    before = float(np.mean(agreement(model.policy, data)))
    stats = behaviour_clone(model, data, epochs=1000)  # 389 samples: many passes
    assert stats["agreement"] >= 0.5 > before + 0.3, (before, stats)
    assert torch.allclose(model.policy.log_std, torch.full((13,), -2.0))  # untouched
    vec.close()


def test_warm_start_needs_a_teacher():
    from tactofind_policies.rl.harness import RLConfig

    assert RLConfig(task="Grasp-v1", algo="ppo", control="joint", warm_start=3).has_teacher
    with pytest.raises(ValueError, match="warm_start=3"):
        RLConfig(task="Grasp-v1", algo="sac", control="joint", warm_start=3)
    with pytest.raises(ValueError, match="warm_start=3"):
        RLConfig(task="Localize-v1", algo="maskable_ppo", warm_start=3)
