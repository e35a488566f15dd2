"""Grasping: the paper's caging grasp at a fixed low height."""

from __future__ import annotations

from tactofind_envs.actions import ActionLayout
from tactofind_policies.base import ScriptedPolicy

DEFAULT_GRASP_LEVEL = 3  # fingertips 4.5 cm above the table: below the middle of most objects


class CagingGraspPolicy(ScriptedPolicy):
    """Grasp-v0: one caging grasp at ``level`` (the env closes, squeezes, lifts and holds)."""

    def __init__(self, layout: ActionLayout, level: int = DEFAULT_GRASP_LEVEL):
        super().__init__()
        self.layout = layout
        self.level = level

    def act(self, obs, state) -> int:
        return self.layout.encode("grasp", self.level)


def grasp_level_from_taps(levels_touched) -> int:
    """A grasp height from the tap levels that touched: about 40 % up the object."""
    if len(levels_touched) == 0:
        return DEFAULT_GRASP_LEVEL
    return int(min(max(1, round(0.4 * max(levels_touched))), 9))
