"""Gymnasium registration of every TactoFind task id.

No ``max_episode_steps`` is registered: one id serves two control modes with different time
limits, so each env truncates itself at its mode's limit (``env.unwrapped.max_episode_steps``).
"""

from __future__ import annotations

import gymnasium as gym

_TASKS = {
    "TactoFind/Localize-v0": "tactofind_envs.tasks.localize:LocalizeEnv",
    "TactoFind/Identify-v0": "tactofind_envs.tasks.identify:IdentifyEnv",
    "TactoFind/Grasp-v0": "tactofind_envs.tasks.grasp:GraspEnv",
    "TactoFind/Retrieve-v0": "tactofind_envs.tasks.retrieve:RetrieveEnv",
}
TASK_IDS = tuple(_TASKS)


def register_tasks() -> None:
    for task_id, entry_point in _TASKS.items():
        if task_id not in gym.registry:
            gym.register(id=task_id, entry_point=entry_point)
