"""TactoFind simulator side: the D'Claw hand, the bin scene, the object set and the tasks.

Importing this package registers the Gymnasium ids ``TactoFind/Localize-v0``,
``TactoFind/Identify-v0``, ``TactoFind/Grasp-v0`` and ``TactoFind/Retrieve-v0``.
"""

from tactofind_envs.registration import TASK_IDS, register_tasks

register_tasks()

__all__ = ["TASK_IDS", "register_tasks"]
