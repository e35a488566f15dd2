"""Training on the kinematic twin, evaluating under physics; shipped agents load and act."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch

import tactofind_envs  # noqa: F401
from tactofind_policies import learned_policy
from tactofind_policies.learned import observation_mask, shipped_agents
from tactofind_policies.rl.harness import RLConfig, evaluate_scripted, train_and_evaluate


def test_two_thousand_kinematic_steps_train_and_evaluate_under_physics():
    cfg = RLConfig(task="Localize-v1", algo="maskable_ppo", steps=2048, seeds=(0,),
                   eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                   env_kwargs={"num_objects": 1, "grid_size": 0.1}, fidelity="kinematic",
                   eval_fidelity="physics", log_dir=None, progress=False)
    results = train_and_evaluate(cfg)
    (episode,) = results["learned"][0]
    assert "is_success" in episode and "center_error" in episode
    assert len(results["scripted"]) == 1


@pytest.mark.parametrize("world", ["physics", "kinematic"])
def test_the_scripted_level_is_measured_in_the_learned_agents_evaluation_world(world):
    """The scripted policy is scored where the learned agents are (``eval_fidelity``): only
    physics moves objects."""
    cfg = RLConfig(task="Localize-v1", algo="maskable_ppo", steps=2048, eval_episodes=1,
                   n_envs=1, object_set="primitives", env_kwargs={"num_objects": 1},
                   eval_fidelity=world, log_dir=None, progress=False)
    (episode,) = evaluate_scripted(cfg)
    assert (episode["displacement"] > 1e-6) == (world == "physics")


def test_bad_fidelity_is_named():
    with pytest.raises(ValueError, match="eval_fidelity"):
        RLConfig(task="Localize-v1", eval_fidelity="fast")


def test_observation_mask_forbids_probed_cells():
    obs = {"probed": np.array([1.0, 0.0, 1.0])}
    assert observation_mask(obs, 4).tolist() == [False, True, False, True]
    assert observation_mask({"contact": np.zeros(3)}, 5) is None


def test_missing_agent_is_named():
    with pytest.raises(FileNotFoundError, match="Retrieve-v1.*shipped: .*grasp_joint"):
        learned_policy("TactoFind/Retrieve-v1", control="joint")


@pytest.mark.parametrize("name", shipped_agents())
def test_shipped_agents_load_act_and_fit_the_action_space(name):
    task, control = name.split("_")
    task_id = f"TactoFind/{task.capitalize()}-v1"
    policy = learned_policy(task_id, control)
    kwargs = dict(policy.info.get("env_kwargs", {}))
    env = gym.make(task_id, control=control, **kwargs)
    obs, _ = env.reset(seed=1_000_000)
    for _ in range(3):
        action, _ = policy.predict(obs, deterministic=True)
        assert env.action_space.contains(np.asarray(action).astype(env.action_space.dtype))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()


def test_an_agent_acts_on_the_keys_it_was_trained_with_and_ignores_newer_ones():
    policy = learned_policy("TactoFind/Localize-v1")
    env = gym.make("TactoFind/Localize-v1", **policy.info.get("env_kwargs", {}))
    obs, _ = env.reset(seed=1_000_000)
    env.close()
    action, _ = policy.predict(obs, deterministic=True)
    newer, _ = policy.predict({**obs, "a_key_added_later": np.ones(4, np.float32)},
                              deterministic=True)
    assert int(newer) == int(action)


def test_an_agent_saved_for_inference_acts_the_same_without_its_optimizer_moments(tmp_path):
    from sb3_contrib import MaskablePPO

    from tactofind_policies.learned import agent_path, save_for_inference

    source = tmp_path / "with_moments.zip"
    model = MaskablePPO.load(str(agent_path("TactoFind/Localize-v1")), device="cpu")
    model.policy.optimizer.zero_grad()  # one Adam step, so the moments exist
    sum(p.sum() for p in model.policy.parameters()).backward()
    model.policy.optimizer.step()
    model.save(source)
    slim = save_for_inference(source, tmp_path / "slim.zip", "maskable_ppo")
    assert slim.stat().st_size < 0.6 * source.stat().st_size
    again = MaskablePPO.load(str(slim), device="cpu")
    assert not again.policy.optimizer.state_dict()["state"]
    for a, b in zip(model.policy.parameters(), again.policy.parameters(), strict=True):
        assert torch.equal(a, b)


def test_shipped_agents_are_small_and_say_how_they_were_trained():
    from tactofind_policies.learned import AGENTS_DIR

    zips = list(AGENTS_DIR.glob("*.zip"))
    assert sum(p.stat().st_size for p in zips) <= 10e6  # the shipped agents' budget: at most 10 MB in all
    for path in zips:
        info = json.loads(path.with_suffix(".json").read_text())
        for key in ("algo", "steps", "fidelity", "env_kwargs", "trained_at", "evaluation"):
            assert key in info, f"{path.with_suffix('.json').name} lacks {key!r}"
