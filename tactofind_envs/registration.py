"""Gymnasium registration of every TactoFind task id."""

from __future__ import annotations

import gymnasium as gym

# id -> (entry point, max_episode_steps for primitive control, for joint control)
_TASKS = {
    "TactoFind/Localize-v0": ("tactofind_envs.tasks.localize:LocalizeEnv", 120, 450),
    "TactoFind/Identify-v0": ("tactofind_envs.tasks.identify:IdentifyEnv", 200, 650),
    "TactoFind/Grasp-v0": ("tactofind_envs.tasks.grasp:GraspEnv", 20, 300),
}
TASK_IDS = tuple(_TASKS)


def _make(entry_point: str, primitive_steps: int, joint_steps: int):
    def factory(**kwargs):
        module_name, class_name = entry_point.split(":")
        import importlib

        cls = getattr(importlib.import_module(module_name), class_name)
        return cls(**kwargs)

    return factory


def register_tasks() -> None:
    for task_id, (entry_point, primitive_steps, joint_steps) in _TASKS.items():
        if task_id in gym.registry:
            continue
        gym.register(id=task_id, entry_point=entry_point, max_episode_steps=primitive_steps,
                     kwargs={})
