"""The runs whose scripted method can be cloned before RL (the warm start), in one table.

``RLConfig`` checks a warm start against it, ``rl.warm_start.teacher_for`` builds the teacher
it names, and the command line's help lists it.
"""

from __future__ import annotations

from typing import NamedTuple


class Teacher(NamedTuple):
    """A scripted teacher and the one kind of run it teaches."""

    name: str
    task: str
    control: str
    algo: str
    actions: str
    what: str  # the teacher, in words

    def teaches(self, cfg) -> bool:
        return (cfg.task, cfg.control, cfg.algo, cfg.actions) == \
            (self.task, self.control, self.algo, self.actions)

    def describe(self) -> str:
        actions = " with actions='candidate'" if self.actions == "candidate" else ""
        return f"{self.task} in {self.control} control{actions} and algo='{self.algo}'"


TEACHERS = (
    Teacher("candidate", "Identify-v1", "primitive", "maskable_ppo", "candidate",
            "candidate tapping (rl.warm_start.teacher_action)"),
    Teacher("pipeline", "Retrieve-v1", "primitive", "maskable_ppo", "env",
            "the scripted pipeline (tactofind_policies.retrieval.RetrievePolicy)"),
    Teacher("joint_grasp", "Grasp-v1", "joint", "ppo", "env",
            "the caging grasp as setpoint deltas (tactofind_policies.joint_grasp)"),
)


def teacher_of(cfg) -> Teacher | None:
    """The teacher of the run ``cfg`` (an ``RLConfig``), or None when it has none."""
    return next((teacher for teacher in TEACHERS if teacher.teaches(cfg)), None)


def runs_with_a_teacher() -> str:
    """The runs ``TEACHERS`` can warm-start, in words."""
    return "; ".join(teacher.describe() for teacher in TEACHERS)
