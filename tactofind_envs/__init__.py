"""TactoFind simulator side: the D'Claw hand, the bin scene, the object set and the tasks.

Importing this package registers the Gymnasium ids ``TactoFind/Localize-v1``,
``TactoFind/Identify-v1``, ``TactoFind/Grasp-v1`` and ``TactoFind/Retrieve-v1``.
"""

from tactofind_envs.registration import TASK_IDS, register_tasks

register_tasks()

__all__ = ["TASK_IDS", "register_tasks"]
