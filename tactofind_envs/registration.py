"""Gymnasium registration of every TactoFind task id."""

from __future__ import annotations

import gymnasium as gym

# id -> (entry point, steps a scripted primitive episode needs, joint-control horizon). The
# registered time limit is the larger of the two, since one id serves both control modes.
_TASKS = {
    "TactoFind/Localize-v0": ("tactofind_envs.tasks.localize:LocalizeEnv", 120, 450),
    "TactoFind/Identify-v0": ("tactofind_envs.tasks.identify:IdentifyEnv", 200, 650),
    "TactoFind/Grasp-v0": ("tactofind_envs.tasks.grasp:GraspEnv", 20, 300),
    "TactoFind/Retrieve-v0": ("tactofind_envs.tasks.retrieve:RetrieveEnv", 400, 1250),
}
TASK_IDS = tuple(_TASKS)


def register_tasks() -> None:
    for task_id, (entry_point, primitive_steps, joint_steps) in _TASKS.items():
        if task_id in gym.registry:
            continue
        gym.register(id=task_id, entry_point=entry_point,
                     max_episode_steps=max(primitive_steps, joint_steps))
