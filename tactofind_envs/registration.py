"""Gymnasium registration of every TactoFind task id.

Every task is registered at its current version, ``TactoFind/<Task>-v1``. A retired version
(``-v0``: the world before readings at the camera rate, the drawn object order and the other
changes each task's ``## Version History`` lists) is not registered, so ``gym.make`` of it
raises Gymnasium's ``gymnasium.error.DeprecatedEnv``, which names the ``-v1`` id.

No ``max_episode_steps`` is registered: one id serves two control modes with different time
limits, so each env truncates itself at its mode's limit (``env.unwrapped.max_episode_steps``).
"""

from __future__ import annotations

import gymnasium as gym

NAMESPACE = "TactoFind"
VERSION = 1  # the current version of every task id; lower versions are retired
_ENTRY_POINTS = {
    "Localize": "tactofind_envs.tasks.localize:LocalizeEnv",
    "Identify": "tactofind_envs.tasks.identify:IdentifyEnv",
    "Grasp": "tactofind_envs.tasks.grasp:GraspEnv",
    "Retrieve": "tactofind_envs.tasks.retrieve:RetrieveEnv",
}
TASK_NAMES = tuple(_ENTRY_POINTS)


def task_id(name: str) -> str:
    """``"Localize"`` (or any version of its id, ``"Localize-v0"``, ``"TactoFind/Localize-v0"``)
    -> the current registered id, ``"TactoFind/Localize-v1"``."""
    return f"{NAMESPACE}/{task_name(name)}-v{VERSION}"


def task_name(task: str) -> str:
    """The task's name without namespace or version: ``"TactoFind/Identify-v0"`` ->
    ``"Identify"``. Records keep the id they were measured with; this is what stays the same
    across versions. A ValueError for a name that is not a TactoFind task."""
    name = task.split("/")[-1].split("-v")[0]
    if name not in _ENTRY_POINTS:
        raise ValueError(f"{task!r} is not a TactoFind task (tasks: {', '.join(TASK_NAMES)})")
    return name


TASK_IDS = tuple(task_id(name) for name in TASK_NAMES)


def register_tasks() -> None:
    for name, entry_point in _ENTRY_POINTS.items():
        if task_id(name) not in gym.registry:
            gym.register(id=task_id(name), entry_point=entry_point)
