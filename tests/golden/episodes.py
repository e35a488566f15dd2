"""Golden episodes: the scripted policy and seeded joint actions on fixed seeds, per task and world.

Three worlds (``WORLDS``): ``ideal`` (the first recording, keys ``{task}/{mode}/{seed}``), the
default ``paper`` world with the default policy (keys ``paper/...``) and the kinematic twin's
primitive tasks (keys ``twin/...``). Recorded with
``cd tests/golden && MUJOCO_GL=egl python episodes.py --record [--only PREFIX]``
(before the World refactor, and once more under scenario="ideal": see tests/test_golden.py;
``--only Grasp-v0/joint`` after joint Grasp's shaping terms changed its rewards;
``--only Identify-v0/scripted`` after the pooled touch encoder named another candidate on
seed 0; ``--only twin/`` after the world layer was composed: the twin's clock sums its moves
as physics runs them, same actions and outcomes; ``--only Retrieve-v0/ paper/Retrieve-v0/
twin/Retrieve-v0/`` after Retrieve's ``identified`` became "the grasped candidate is the
target" by the candidates' matching to the objects, the old distance test kept as info
``grasped_near_target``: same actions and rewards; ``paper/`` seed 2 now counts as identified,
its chosen candidate standing for the target though 7.5 cm or more from it; ``--only
paper/Localize-v0/joint paper/Identify-v0/joint paper/Grasp-v0/joint paper/Retrieve-v0/joint``
after joint readings gained ``joint_encoder_noise``: only the observed joints moved) and replayed by
tests/test_golden.py: a change that claims "behaviour unchanged" must reproduce the same
actions, rewards and end-of-episode info.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.registration import task_id

GOLDEN_FILE = Path(__file__).with_name("episodes.json")
SEEDS = (0, 1, 2)
# The tasks as the keys name them: recorded as -v0 ids, kept so; an episode makes the task's
# current id (``task_id``: TactoFind/Localize-v1), and a change that claims "behaviour
# unchanged" across the -v1 rename reproduces them all.
TASKS = ("Localize-v0", "Identify-v0", "Grasp-v0", "Retrieve-v0")
TWIN_TASKS = ("Localize-v0", "Identify-v0", "Retrieve-v0")
JOINT_STEPS = 30
ROBOT_KEYS = ("tip_pos", "contact", "contact_area", "joints")


@dataclass(frozen=True)
class GoldenWorld:
    """One world the goldens cover: env keywords, the scripted variant, tasks and modes."""

    prefix: str  # of the keys in episodes.json
    keywords: dict
    policy_variant: str = "tactofind"
    tasks: tuple = TASKS
    modes: tuple = ("scripted", "joint")


# The physics worlds replay stepping every substep (fast_forward=False), the reference the
# free-air jumps are measured against: jumped and stepped states agree to about 1e-11 m, and
# contacts amplify that (tests/test_free_air.py and benchmarks/results/agreement_fast_forward.md
# compare the two).
STEPPED = {"fast_forward": False}
WORLDS = (
    # The first recording predates scenarios (scenario="ideal" reproduces its world) and the
    # low grasp (tactofind_policies.grasping): its policy is the high_grasp variant.
    GoldenWorld("", {"scenario": "ideal", **STEPPED}, "high_grasp"),
    GoldenWorld("paper/", dict(STEPPED)),
    GoldenWorld("twin/", {"fidelity": "kinematic"}, tasks=TWIN_TASKS, modes=("scripted",)),
)
IDEAL = WORLDS[0]


def golden_cases():
    """(key, world, task, mode, seed) of every golden episode."""
    for world in WORLDS:
        for task in world.tasks:
            for mode in world.modes:
                for seed in SEEDS:
                    yield f"{world.prefix}{task}/{mode}/{seed}", world, task, mode, seed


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


def scripted_episode(task: str, seed: int, world: GoldenWorld = IDEAL) -> dict:
    from tactofind_policies import scripted_policy

    env = gym.make(task_id(task), **world.keywords)
    policy = scripted_policy(env, world.policy_variant)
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


def joint_episode(task: str, seed: int, world: GoldenWorld = IDEAL) -> dict:
    env = gym.make(task_id(task), control="joint", **world.keywords)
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


EPISODES = {"scripted": scripted_episode, "joint": joint_episode}


def record_all(only: tuple = ()) -> dict:
    """Every golden episode, or those whose key starts with one of ``only`` (the others are
    read back from the file)."""
    golden = json.loads(GOLDEN_FILE.read_text()) if only else {}
    for key, world, task, mode, seed in golden_cases():
        if not only or key.startswith(only):
            golden[key] = EPISODES[mode](task, seed, world)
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
