"""Golden episodes: the scripted policy and seeded joint actions on fixed seeds, per task.

Recorded with ``cd tests/golden && MUJOCO_GL=egl python episodes.py --record [--only PREFIX]``
(before the World refactor, and once more under scenario="ideal": see tests/test_golden.py;
``--only Grasp-v0/joint`` after joint Grasp's shaping terms changed its rewards;
``--only Identify-v0/scripted`` after the pooled touch encoder named another candidate on
seed 0) and replayed by
tests/test_golden.py: a change that claims "behaviour unchanged" must reproduce the same
actions, rewards and end-of-episode info.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import tactofind_envs  # noqa: F401  (registers the ids)

GOLDEN_FILE = Path(__file__).with_name("episodes.json")
SEEDS = (0, 1, 2)
TASKS = ("Localize-v0", "Identify-v0", "Grasp-v0", "Retrieve-v0")
JOINT_STEPS = 30
ROBOT_KEYS = ("tip_pos", "contact", "contact_area", "joints")
# The recording predates scenarios; its world is what scenario="ideal" reproduces.
SCENARIO = {"scenario": "ideal"}
# ... and the low grasp (tactofind_policies.grasping): its policy is the high_grasp variant.
POLICY_VARIANT = "high_grasp"


def plain(value):
    """JSON-ready copy of an info value (arrays to lists, numpy scalars to Python)."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def scripted_episode(task: str, seed: int) -> dict:
    from tactofind_policies import scripted_policy

    env = gym.make(f"TactoFind/{task}", **SCENARIO)
    policy = scripted_policy(env, POLICY_VARIANT)
    obs, _ = env.reset(seed=seed)
    actions, rewards = [], []
    while True:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(int(action))
        rewards.append(float(reward))
        if terminated or truncated:
            break
    env.close()
    return {"actions": actions, "rewards": rewards, "terminated": bool(terminated),
            "info": plain(info)}


def joint_episode(task: str, seed: int) -> dict:
    env = gym.make(f"TactoFind/{task}", control="joint", **SCENARIO)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rewards = []
    for _ in range(JOINT_STEPS):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        if terminated or truncated:
            break
    env.close()
    return {"rewards": rewards, "robot": {k: plain(obs[k]) for k in ROBOT_KEYS}}


def record_all(only: tuple = ()) -> dict:
    """Every golden episode, or those whose key starts with one of ``only`` (the others are
    read back from the file)."""
    golden = json.loads(GOLDEN_FILE.read_text()) if only else {}
    for task in TASKS:
        for seed in SEEDS:
            for mode, run in (("scripted", scripted_episode), ("joint", joint_episode)):
                key = f"{task}/{mode}/{seed}"
                if not only or key.startswith(only):
                    golden[key] = run(task, seed)
    return golden


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", action="store_true", help="overwrite episodes.json")
    parser.add_argument("--only", nargs="+", default=(), metavar="PREFIX",
                        help="re-record only these keys, e.g. Grasp-v0/joint")
    args = parser.parse_args()
    golden = record_all(tuple(args.only))
    if args.record:
        tmp = GOLDEN_FILE.with_suffix(".tmp")
        tmp.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        tmp.replace(GOLDEN_FILE)
    print(json.dumps({k: v.get("info", {}).get("is_success") for k, v in golden.items()}))


if __name__ == "__main__":
    main()
