"""RL smoke tests: every task trains with PPO for a few thousand steps and evaluates; the bench
harness runs end to end (MaskablePPO under SubprocVecEnv, same seeds for learned and scripted)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import tactofind_envs  # noqa: F401
from tactofind.bench.rl import write_report
from tactofind_policies.rl import RLConfig, plot_learning_curve, train_and_evaluate
from tactofind_policies.rl.harness import summarize

# Episode caps: short where resets are cheap, long where the reset taps the target (~0.3 s).
HORIZON = {"Localize-v1": 40, "Identify-v1": 400, "Grasp-v1": 40, "Retrieve-v1": 400}


@pytest.mark.parametrize("task", list(HORIZON))
def test_ppo_trains_and_evaluates(task):
    """Joint control (cheap 50 ms steps), short episodes, a few thousand PPO steps."""
    torch.set_num_threads(1)
    env = Monitor(gym.make(f"TactoFind/{task}", control="joint", object_set="primitives",
                           max_episode_steps=HORIZON[task]))
    model = PPO("MultiInputPolicy", env, n_steps=512, batch_size=128, n_epochs=1, seed=0,
                device="cpu", policy_kwargs=dict(net_arch=[32, 32]))
    model.learn(2048)
    assert model.num_timesteps >= 2048
    env.reset(seed=123)
    rewards, lengths = evaluate_policy(model, env, n_eval_episodes=1, return_episode_rewards=True)
    assert len(rewards) == 1 and np.isfinite(rewards).all()
    assert all(1 <= n <= HORIZON[task] for n in lengths)
    env.close()


def test_bench_harness_masked_ppo_same_seeds(tmp_path):
    cfg = RLConfig(task="Localize-v1", algo="maskable_ppo", control="primitive", steps=32,
                   seeds=(0,), eval_episodes=2, n_envs=2, curve_points=1, curve_episodes=2,
                   object_set="primitives", max_episode_steps=4, log_dir=None, progress=False,
                   env_kwargs={"num_objects": 1},
                   hyperparams={"n_steps": 16, "batch_size": 16, "n_epochs": 1})
    results = train_and_evaluate(cfg)
    learned = results["learned"][0]
    assert [e["seed"] for e in learned] == [e["seed"] for e in results["scripted"]]
    assert all(1 <= e["length"] <= 4 for e in learned + results["scripted"])
    assert len(results["curves"][0]) >= 2  # step 0 and at least one later point
    png = plot_learning_curve(results["curves"], summarize(results["scripted"], ()),
                              tmp_path / "curve.png", "smoke")
    md = write_report(results, tmp_path, ["- run: smoke"], png.name)
    text = md.read_text()
    assert "| learned: maskable_ppo" in text and "| scripted: tactofind" in text
    assert png.stat().st_size > 1000


def test_bad_config_names_the_parameter():
    with pytest.raises(ValueError, match="algo='sac' needs control='joint'"):
        RLConfig(algo="sac", control="primitive")
    with pytest.raises(ValueError, match="task="):
        RLConfig(task="Nope-v0")


def test_cli_parses_bench_rl():
    from tactofind.cli import build_parser

    args = build_parser().parse_args(["bench", "rl", "--task", "Grasp-v1", "--algo", "sac",
                                      "--control", "joint", "--steps", "100", "--seeds", "2"])
    assert callable(args.func) and args.algo == "sac" and args.seeds == 2 and args.n_envs == 2
    assert (args.backend, args.address, args.workers) == ("local", None, 1)
    args = build_parser().parse_args(["bench", "rl", "--backend", "ray", "--address", "auto"])
    assert (args.backend, args.address) == ("ray", "auto")


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["local", "ray"])
def test_training_seeds_as_job_units_match_the_serial_run(backend):
    """`tactofind bench rl --backend local|ray`: one unit per training seed, same episodes."""
    from tactofind.jobs import make_pool

    if backend == "ray":
        pytest.importorskip("ray")
    cfg = RLConfig(task="Localize-v1", algo="maskable_ppo", control="primitive", steps=32,
                   seeds=(0, 1), eval_episodes=2, n_envs=1, curve_points=0,
                   object_set="primitives", max_episode_steps=4, log_dir=None, progress=False,
                   env_kwargs={"num_objects": 1},
                   hyperparams={"n_steps": 16, "batch_size": 16, "n_epochs": 1})
    serial = train_and_evaluate(cfg)
    with make_pool(backend, 2) as pool:
        mapped = train_and_evaluate(cfg, map_fn=pool.imap_unordered)
    same = lambda key: json.dumps(mapped[key], sort_keys=True) == json.dumps(serial[key], sort_keys=True)  # noqa: E731,E501 (NaN-aware)
    assert same("learned") and same("scripted")


def test_bench_rl_command_writes_its_report(tmp_path):
    from tactofind.cli import main

    code = main(["bench", "rl", "--task", "Localize-v1", "--algo", "maskable_ppo", "--steps", "16",
                 "--seeds", "1", "--eval-episodes", "1", "--n-envs", "1", "--curve-points", "0",
                 "--object-set", "primitives", "--max-episode-steps", "3", "--num-objects", "1",
                 "--out", str(tmp_path), "--log-dir", "", "--no-progress"])
    assert code == 0
    text = (tmp_path / "rl_localize_primitive_maskable_ppo.md").read_text()
    assert "- run: `tactofind bench rl" in text and "- workers: local process pool, 1 worker" in text
    assert (tmp_path / "rl_localize_primitive_maskable_ppo.json").is_file()


def test_joint_grasp_harness_warm_starts_and_reports_the_joint_teacher(tmp_path):
    """Grasp-v1 in joint control: cloned from the setpoint-delta grasp, kept during RL, and
    the report scores that teacher on the same seeds beside the primitive grasp."""
    cfg = RLConfig(task="Grasp-v1", algo="ppo", control="joint", steps=64, seeds=(0,),
                   eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                   max_episode_steps=40, log_dir=None, progress=False, warm_start=1,
                   keep_clone=1.0, hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1})
    results = train_and_evaluate(cfg)
    assert [e["seed"] for e in results["scripted_joint"]] == [e["seed"] for e in results["learned"][0]]
    text = write_report(results, tmp_path, ["- run: smoke"]).read_text()
    assert "| scripted: tactofind, as setpoint deltas | joint |" in text


def test_evaluation_envs_draw_novel_objects_by_default():
    from tactofind_policies.rl.harness import env_factory

    cfg = RLConfig(task="Localize-v1", n_envs=1, vec_env="dummy", log_dir=None, progress=False)
    splits = {}
    for name, factory in (("train", env_factory(cfg)),
                          ("eval", env_factory(cfg, evaluation=True)),
                          ("eval test", env_factory(RLConfig(task="Localize-v1",
                                                             eval_object_split="test"),
                                                    evaluation=True))):
        env = factory()
        splits[name] = env.unwrapped.config["object_split"]
        env.close()
    assert splits == {"train": "train", "eval": "val", "eval test": "test"}
    with pytest.raises(ValueError, match="eval_object_split"):
        RLConfig(task="Localize-v1", eval_object_split="novel")
