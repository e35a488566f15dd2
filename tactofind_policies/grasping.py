"""Grasping: the paper's caging grasp, low on the object.

The paper closes the fingers "until the fingertips touch the object" and lifts; it does not say
at what height. Caging higher, at level 3 (tips 4.5 cm above the table) in Grasp-v1 and at 40 %
of the highest tap level that touched in Retrieve-v1, slips off in the paper's world (objects
in any stable pose, many under 6 cm tall, tapered cones and bottles): on 200
development scenes of Grasp-v0 (seeds 600,000..600,199) the grasp lifted 81 % at level 0,
77 % at level 1 and, on the first 80 of them, 54 % at level 3 and 19 % at level 6. So the
scripted grasp cages at level 0, tips 1.5 cm above the table (they do not touch it: the lowest
tip stayed above 1.4 cm through the close, squeeze and lift). The higher cage remains as the
``high_grasp`` policy variant, the ablation row of the tables.
"""

from __future__ import annotations

from tactofind_envs.actions import ActionLayout
from tactofind_policies.base import ScriptedPolicy

DEFAULT_GRASP_LEVEL = 0  # fingertips 1.5 cm above the table: under the widest part of most objects
HIGH_GRASP_LEVEL = 3  # the high_grasp variant's Grasp-v1 height, 4.5 cm


class CagingGraspPolicy(ScriptedPolicy):
    """Grasp-v1: one caging grasp at ``level`` (the env closes, squeezes, lifts and holds)."""

    def __init__(self, layout: ActionLayout, level: int = DEFAULT_GRASP_LEVEL):
        super().__init__()
        self.layout = layout
        self.level = level

    def act(self, obs, state) -> int:
        return self.layout.encode("grasp", self.level)


def grasp_level_from_taps(levels_touched) -> int:
    """The high_grasp variant's Retrieve grasp height: about 40 % up the object, from the tap
    levels that touched."""
    if len(levels_touched) == 0:
        return HIGH_GRASP_LEVEL
    return int(min(max(1, round(0.4 * max(levels_touched))), 9))
