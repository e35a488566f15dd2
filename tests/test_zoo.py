"""The RL Zoo hyperparameter files (tactofind_policies/zoo/): an entry for every registered id,
and rl_zoo3 trains SAC in joint control with one (PPO's command is in docs/using.md)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tactofind_envs import TASK_IDS

ZOO = Path(__file__).resolve().parents[1] / "tactofind_policies" / "zoo"
CONTROL = {"ppo": "primitive", "sac": "joint"}


@pytest.mark.parametrize("algo", sorted(CONTROL))
def test_every_task_has_hyperparameters(algo):
    entries = yaml.safe_load((ZOO / f"{algo}.yml").read_text())
    assert sorted(entries) == sorted(TASK_IDS)
    for entry in entries.values():
        assert entry["policy"] == "MultiInputPolicy"
        assert entry["env_kwargs"] == {"control": CONTROL[algo]}


def test_rl_zoo_trains_sac_from_its_file(tmp_path):
    pytest.importorskip("rl_zoo3")
    task = next(t for t in TASK_IDS if "/Grasp-" in t)
    run = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "sac", "--env", task,
         "--gym-packages", "tactofind_envs", "--conf-file", str(ZOO / "sac.yml"), "-n", "16",
         "--hyperparams", "learning_starts:8", "batch_size:8", "buffer_size:64",
         "--env-kwargs", "control:'joint'", "num_objects:1", "--eval-freq", "-1",
         "--log-folder", str(tmp_path), "--seed", "0"],
        capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"}, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert list(tmp_path.glob("sac/*/*.zip")), run.stdout[-2000:]
