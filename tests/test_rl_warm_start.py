"""Warm start: the scripted teacher in candidate actions, and cloning it into a fresh agent."""

from __future__ import annotations

import numpy as np
import pytest

from tactofind_policies.rl.harness import RLConfig, env_factory, make_vec
from tactofind_policies.rl.warm_start import behaviour_clone, demonstrations


def _cfg(**kw):
    return RLConfig(task="Identify-v1", algo="maskable_ppo", steps=64, seeds=(0,),
                    eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                    env_kwargs={"num_objects": 3, "fidelity": "kinematic"}, actions="candidate",
                    log_dir=None, progress=False, **kw)


def _env(cfg):
    return env_factory(cfg)()


def test_the_teacher_taps_every_candidate_then_declares_once():
    env = _env(_cfg())
    observations, actions, masks, returns, decisive = demonstrations(env, 2, gamma=0.99)
    assert (masks[np.arange(len(actions)), actions]).all()  # only valid choices
    declares = np.flatnonzero(actions >= 3)
    assert len(declares) == 2  # one per episode, each its episode's last step
    assert not masks[declares, :3].any()  # declared only when every candidate was tapped out
    assert returns.shape == actions.shape and observations["candidate_taps"].shape[0] == len(actions)
    assert (decisive == (actions >= 3)).all()  # the declares decide


def test_cloning_makes_a_fresh_agent_act_like_the_teacher():
    from tactofind_policies.rl.harness import make_agent

    cfg = _cfg()
    vec = make_vec(cfg)
    model = make_agent(cfg, vec, seed=0)
    data = demonstrations(_env(cfg), 12, gamma=model.gamma)
    observations, actions, masks, _, _ = data
    import torch

    with torch.no_grad():
        obs, _ = model.policy.obs_to_tensor(observations)
        before = model.policy.get_distribution(obs, action_masks=masks).get_actions(True).numpy()
    stats = behaviour_clone(model, data, epochs=100)  # few samples: more passes
    assert stats["agreement"] >= 0.95 > float(np.mean(before == actions))
    assert stats["decision_agreement"] >= 11 / 12  # the answer too, not only the taps
    vec.close()


def test_warm_start_needs_candidate_actions_and_maskable_ppo():
    with pytest.raises(ValueError, match="warm_start=5"):
        RLConfig(task="Identify-v1", algo="maskable_ppo", warm_start=5)
    with pytest.raises(ValueError, match="warm_start=-1"):
        _cfg(warm_start=-1)
    assert "warm_start" in _cfg(warm_start=3).identity()
    assert "warm_start" not in _cfg().identity()  # older checkpoints still resume


def test_keep_clone_needs_the_warm_start_and_decays_by_its_half_life():
    from tactofind_policies.rl.warm_start import CLONE_HALF_LIFE, clone_weight

    with pytest.raises(ValueError, match="keep_clone=0.5"):
        _cfg(keep_clone=0.5)  # no demonstrations to keep
    with pytest.raises(ValueError, match="keep_clone=-1"):
        _cfg(warm_start=3, keep_clone=-1)
    assert _cfg(warm_start=3, keep_clone=0.5).identity()["keep_clone"] == 0.5
    assert "keep_clone" not in _cfg(warm_start=3).identity()
    assert clone_weight(2.0, 0) == 2.0
    assert clone_weight(2.0, CLONE_HALF_LIFE) == pytest.approx(1.0)
    assert clone_weight(2.0, 3 * CLONE_HALF_LIFE) == pytest.approx(0.25)


def test_kept_cloning_pulls_a_drifted_policy_back_to_the_teacher():
    """The callback's steps, between PPO updates, raise the agreement of an agent that is not
    the teacher, and leave PPO's own learning rate as it was."""
    from stable_baselines3.common.logger import configure

    from tactofind_policies.rl.harness import make_agent
    from tactofind_policies.rl.warm_start import agreement, keep_clone_callback

    cfg = _cfg(warm_start=12, keep_clone=10.0)
    vec = make_vec(cfg)
    model = make_agent(cfg, vec, seed=0)  # fresh: far from the teacher
    model.set_logger(configure(None, []))
    data = demonstrations(_env(cfg), 12, gamma=model.gamma)
    before = float(np.mean(agreement(model.policy, data)))
    callback = keep_clone_callback(data, cfg.keep_clone, batches=20)
    callback.init_callback(model)
    rate = model.policy.optimizer.param_groups[0]["lr"]
    for _ in range(10):
        callback.on_rollout_start()
    after = float(np.mean(agreement(model.policy, data)))
    assert model.policy.optimizer.param_groups[0]["lr"] == rate
    assert after >= 0.9 > before
    vec.close()


def test_sample_weights_give_the_decisions_as_much_weight_as_all_other_samples():
    from tactofind_policies.rl.warm_start import sample_weights

    w = sample_weights(np.array([False] * 9 + [True] * 3))
    assert w[:9].sum() == pytest.approx(w[9:].sum()) and (w[:9] == 1).all()
    assert (sample_weights(np.zeros(4, bool)) == 1).all()  # continuous actions: all alike


def _retrieve_cfg(**kw):
    return RLConfig(task="Retrieve-v1", algo="maskable_ppo", steps=64, seeds=(0,),
                    eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                    env_kwargs={"fidelity": "kinematic"}, log_dir=None, progress=False, **kw)


def test_retrieve_teacher_is_the_scripted_pipeline_and_its_decisions_are_cluster_and_grasp():
    from tactofind_policies.rl.warm_start import teacher_data

    cfg = _retrieve_cfg(warm_start=2)
    assert cfg.has_teacher
    env = _env(cfg)
    layout = env.unwrapped.action_layout
    cells = len(range(layout.size)[layout.segment("probe")])
    env.close()
    data = teacher_data(cfg, 2, gamma=0.99)
    names = [layout.decode(int(a))[0] for a in data.actions]
    assert (data.masks[np.arange(len(names)), data.actions]).all()  # only valid choices
    assert names.count("grasp") == 2 and names.count("cluster") == 2  # once per episode
    assert names.count("probe") == 2 * cells and "tap" in names  # every cell, then tapping
    assert [n for n, d in zip(names, data.decisive, strict=True) if d] == \
        ["cluster", "grasp", "cluster", "grasp"]


def test_retrieve_warm_start_needs_the_envs_own_actions_and_maskable_ppo():
    with pytest.raises(ValueError, match="warm_start=3"):
        RLConfig(task="Retrieve-v1", algo="ppo", warm_start=3)
    assert RLConfig(task="Retrieve-v1", algo="maskable_ppo").has_teacher
