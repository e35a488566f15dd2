"""Candidate-level actions for Identify-v1 agents: the paper's level rule replayed from the
observation, the same taps as the scripted policy, masks, and a trained agent acting on the
plain env through LearnedPolicy."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind_policies.encoder import RadialHistogramMatcher
from tactofind_policies.identification import TappingIdentifyPolicy
from tactofind_policies.rl.candidate_tapping import CandidateTapping, next_levels, wrap_actions
from tactofind_policies.rl.features import TouchSimilarity
from tactofind_policies.rl.harness import RLConfig
from tactofind_policies.rl.warm_start import teacher_action

N = 3


def _identify():
    return gym.make("TactoFind/Identify-v1", object_set="primitives", num_objects=N,
                    fidelity="kinematic")


def _wrapped():
    return CandidateTapping(TouchSimilarity(_identify(), matcher=RadialHistogramMatcher()))


def _tap_all_then_best(env, obs):
    """Tap the first unfinished candidate; when all are finished, declare the most similar."""
    return teacher_action(obs, env.action_masks())


@pytest.mark.parametrize("seed", [11, 12])
def test_tapping_every_candidate_replays_the_scripted_policy(seed):
    """Same level rule, same relocalizations: the same taps, points and answer as
    TappingIdentifyPolicy with the same matcher."""
    scripted_env = _identify()
    policy = TappingIdentifyPolicy(scripted_env.unwrapped.action_layout, N,
                                   matcher=RadialHistogramMatcher())
    obs, _ = scripted_env.reset(seed=seed)
    state, done = policy.new_state(), False
    while not done:
        obs, _, term, trunc, scripted = scripted_env.step(policy.act(obs, state))
        done = term or trunc
    env = _wrapped()
    obs, _ = env.reset(seed=seed)
    done, steps = False, 0
    while not done:
        obs, _, term, trunc, info = env.step(_tap_all_then_best(env, obs))
        done, steps = term or trunc, steps + 1
    for key in ("taps", "successful_taps", "declared", "is_success"):
        assert info[key] == scripted[key], key
    assert steps == info["taps"] + 1  # one agent step per tap (relocalizing included), + declare


def test_next_levels_follow_the_rule_and_masks_close_finished_candidates():
    env = _wrapped()
    obs, _ = env.reset(seed=4)
    levels, finished = next_levels(obs)
    assert levels.tolist() == [0] * N and not finished.any()
    assert env.action_masks().all()
    while env.action_masks()[0]:
        obs, *_ = env.step(0)
    levels, finished = next_levels(obs)
    taps = obs["candidate_taps"].reshape(N, -1)
    assert finished.tolist() == [True, False, False]
    assert taps[0].max() == 1 and taps[0].sum() == np.count_nonzero(taps[0])  # once per level
    assert (taps[0, : int(taps[0].sum())] == 1).all()  # bottom up, no level skipped
    assert taps[1:].sum() == 0
    mask = env.action_masks()
    assert mask.tolist() == [False, True, True] + [True] * N
    assert env.observation_space.contains(obs)


def test_the_wrapper_passes_the_env_checkers():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    gym_check(_wrapped(), skip_render_check=True)
    sb3_check(_wrapped(), warn=False)


def test_candidate_actions_are_for_identify_only():
    with pytest.raises(ValueError, match="Identify-v1 only"):
        wrap_actions(gym.make("TactoFind/Localize-v1", object_set="primitives"), "Localize-v1",
                     "candidate")
    with pytest.raises(ValueError, match="actions='bogus'"):
        wrap_actions(_identify(), "Identify-v1", "bogus")
    with pytest.raises(ValueError, match="actions='candidate' is for Identify-v1"):
        RLConfig(task="Localize-v1", algo="maskable_ppo", actions="candidate")
    with pytest.raises(ValueError, match="not in 0..5"):
        env = _wrapped()
        env.reset(seed=0)
        env.step(2 * N)


def test_a_candidate_agent_acts_the_same_on_the_plain_env(tmp_path, monkeypatch):
    """A shipped agent with candidate actions, predict()ing on a plain Identify-v1, makes the
    env actions the wrapper would make for the same model: the same episode."""
    import tactofind_policies.learned as learned
    from tactofind_policies.rl.harness import train_and_evaluate

    monkeypatch.setattr(learned, "AGENTS_DIR", tmp_path / "agents")
    cfg = RLConfig(task="Identify-v1", algo="maskable_ppo", steps=64, seeds=(0,),
                   eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                   env_kwargs={"num_objects": N}, fidelity="kinematic",
                   eval_fidelity="kinematic", log_dir=str(tmp_path), actions="candidate",
                   progress=False)
    results = train_and_evaluate(cfg)
    path = learned.ship_agent(results, measured_at="abc1234")
    assert json.loads(path.with_suffix(".json").read_text())["actions"] == "candidate"
    policy = learned.learned_policy("TactoFind/Identify-v1")
    model = policy.model
    wrapped = CandidateTapping(TouchSimilarity(_identify(), matcher=RadialHistogramMatcher()))
    plain = _identify()
    seed = 1_000_000
    obs_w, _ = wrapped.reset(seed=seed)
    obs_p, _ = plain.reset(seed=seed)
    done = False
    while not done:
        choice, _ = model.predict(obs_w, deterministic=True, action_masks=wrapped.action_masks())
        obs_w, _, term, trunc, info_w = wrapped.step(int(choice))
        done = term or trunc
    done = False
    while not done:
        action, _ = policy.predict(obs_p, deterministic=True)
        obs_p, _, term, trunc, info_p = plain.step(int(action))
        done = term or trunc
    for key in ("taps", "successful_taps", "declared"):
        assert info_p[key] == info_w[key], key


class _TapAllModel:
    """A stand-in agent in candidate actions: tap the first unfinished candidate, then declare
    the most similar (an episode with every kind of step, unlike an untrained model's)."""

    action_space = gym.spaces.Discrete(2 * N)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        from tactofind_policies.rl.candidate_tapping import candidate_mask

        return np.array(teacher_action(obs, candidate_mask(obs))), None


def test_learned_policy_maps_candidate_choices_to_the_wrappers_env_actions():
    from tactofind_policies.learned import LearnedPolicy

    policy = LearnedPolicy(_TapAllModel(), {"task": "Identify-v1", "control": "primitive",
                                            "actions": "candidate", "similarity": "histogram"})
    plain = _identify()
    wrapped = _wrapped()
    for seed in (21, 22):
        obs_w, _ = wrapped.reset(seed=seed)
        done = False
        while not done:
            obs_w, _, term, trunc, info_w = wrapped.step(_tap_all_then_best(wrapped, obs_w))
            done = term or trunc
        obs_p, _ = plain.reset(seed=seed)
        done, relocalized = False, 0
        while not done:
            action, _ = policy.predict(obs_p)
            relocalized += plain.unwrapped.action_layout.decode(int(action))[0] == "relocalize"
            obs_p, _, term, trunc, info_p = plain.step(int(action))
            done = term or trunc
        assert info_w["taps"] > 0 and relocalized > 0
        for key in ("taps", "successful_taps", "declared", "is_success"):
            assert info_p[key] == info_w[key], key


def test_bench_rl_refuses_bad_env_kwargs_by_name():
    base = [sys.executable, "-m", "tactofind.cli", "bench", "rl", "--task", "Identify-v1",
            "--object-set", "primitives", "--steps", "8"]
    bad_json = subprocess.run(base + ["--env-kwargs", "{time_cost"], capture_output=True, text=True)
    assert bad_json.returncode == 2 and "--env-kwargs is not valid JSON" in bad_json.stderr
    unknown = subprocess.run(base + ["--env-kwargs", '{"time_costs": 0.001}'],
                             capture_output=True, text=True)
    assert unknown.returncode == 2 and "time_costs" in unknown.stderr, unknown.stderr
