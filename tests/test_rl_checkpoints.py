"""Training checkpoints: a stopped seed resumes from its last checkpoint, a finished one is not
rerun, and a checkpoint of another run is refused by name."""

from __future__ import annotations

import json

import pytest

from tactofind_policies.rl.checkpoints import SeedRun
from tactofind_policies.rl.harness import RLConfig, train_seed


def _cfg(tmp_path, steps, **kw):
    return RLConfig(task="Localize-v1", algo="maskable_ppo", steps=steps, seeds=(0,),
                    eval_episodes=1, n_envs=1, curve_points=0, object_set="primitives",
                    env_kwargs={"num_objects": 1, "grid_size": 0.1}, fidelity="kinematic",
                    eval_fidelity="kinematic", log_dir=str(tmp_path), checkpoint_every=64,
                    progress=False, **kw)


def test_a_longer_budget_resumes_from_the_checkpoint(tmp_path):
    first = train_seed((_cfg(tmp_path, 128), 0))
    run_dir = tmp_path / "checkpoints" / "rl_localize_primitive_maskable_ppo_s0"
    assert json.loads((run_dir / "progress.json").read_text())["steps"] == 128
    again = train_seed((_cfg(tmp_path, 128), 0))
    assert json.dumps(again) == json.dumps(first, default=float)  # read back, not retrained
    longer = train_seed((_cfg(tmp_path, 256), 0))
    progress = json.loads((run_dir / "progress.json").read_text())
    assert progress["steps"] == 256  # continued from 128, not restarted at 0
    assert longer["train_wall"] >= first["train_wall"]


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    train_seed((_cfg(tmp_path, 64), 0))
    other = _cfg(tmp_path, 64, hyperparams={"n_epochs": 2})
    with pytest.raises(ValueError, match="hyperparams"):
        SeedRun(other.log_dir, other.name, 0, other.identity()).result()


def test_a_shipped_agent_loads_behind_predict_with_its_training_record(tmp_path, monkeypatch):
    import gymnasium as gym
    import numpy as np

    import tactofind_policies.learned as learned
    from tactofind_policies.rl.harness import train_and_evaluate

    monkeypatch.setattr(learned, "AGENTS_DIR", tmp_path / "agents")
    cfg = _cfg(tmp_path, 64)
    results = train_and_evaluate(cfg)
    path = learned.ship_agent(results, measured_at="abc1234")
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["trained_at"] == "abc1234" and info["steps"] == 64
    assert info["evaluation"]["seeds"] == [1_000_000, 1_000_000]
    policy = learned.learned_policy("TactoFind/Localize-v1")
    env = gym.make("TactoFind/Localize-v1", object_set="primitives", num_objects=1, grid_size=0.1,
                   fidelity="kinematic")
    obs, _ = env.reset(seed=1_000_000)
    action, _ = policy.predict(obs, action_masks=env.unwrapped.action_masks())
    assert env.action_space.contains(np.int64(action)) and env.unwrapped.action_masks()[action]
    env.close()
