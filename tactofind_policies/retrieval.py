"""The full TactoFind pipeline on Retrieve-v0: probe, cluster, tap and identify, grasp."""

from __future__ import annotations

import numpy as np

from tactofind_envs.tapping import MAX_LEVELS
from tactofind_envs.tasks.grasp import GRASP_LEVELS
from tactofind_policies.base import ScriptedPolicy
from tactofind_policies.grasping import grasp_level_from_taps
from tactofind_policies.identification import TappingIdentifyPolicy, sequence_from_slots


class RetrievePolicy(ScriptedPolicy):
    """Grid-probe every cell, cluster, tap every candidate (with relocalization), grasp the
    candidate most similar to the target at a height from its taps."""

    def __init__(self, num_cells: int, num_objects: int, matcher=None, relocalize: bool = True):
        super().__init__()
        self.m, self.k = num_cells, num_objects
        self.identify = TappingIdentifyPolicy(num_objects, matcher, relocalize, offset=num_cells + 1)
        self.grasp_offset = num_cells + 1 + num_objects * (MAX_LEVELS + 1)

    def new_state(self):
        return {"clustered": False, "tapping": self.identify.new_state()}

    def act(self, obs, state) -> int:
        unprobed = np.flatnonzero(obs["probed"] < 0.5)
        if len(unprobed):
            return int(unprobed[0])
        if not state["clustered"]:
            state["clustered"] = True
            return self.m
        action = self.identify.act(obs, state["tapping"])
        if action < self.identify.declare_action(0):
            return action
        j = self.identify.last_choice
        _, _, levels = sequence_from_slots(*self.identify.candidate_slots(obs, j))
        level = grasp_level_from_taps(levels)
        return self.grasp_offset + j * GRASP_LEVELS + level
