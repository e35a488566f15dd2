"""The full TactoFind pipeline on Retrieve-v0: probe, cluster, tap and identify, grasp."""

from __future__ import annotations

import numpy as np

from tactofind_envs.actions import ActionLayout
from tactofind_policies.base import ScriptedPolicy
from tactofind_policies.grasping import grasp_level_from_taps
from tactofind_policies.identification import (
    TappingIdentifyPolicy,
    candidate_slots,
    sequence_from_slots,
)
from tactofind_policies.localization import answer_k


class RetrievePolicy(ScriptedPolicy):
    """Grid-probe every cell, cluster, tap every candidate (with relocalization), grasp the
    candidate most similar to the target at a height from its taps."""

    def __init__(self, layout: ActionLayout, num_candidates: int, matcher=None,
                 relocalize: bool = True):
        super().__init__()
        self.layout = layout
        self.identify = TappingIdentifyPolicy(layout, num_candidates, matcher, relocalize)

    def new_state(self):
        return {"clustered": False, "tapping": None}

    def act(self, obs, state) -> int:
        unprobed = np.flatnonzero(obs["probed"] < 0.5)
        if len(unprobed):
            return self.layout.encode("probe", int(unprobed[0]))
        if not state["clustered"]:
            state["clustered"] = True
            k_index = answer_k(self.layout, "cluster", obs)
            state["tapping"] = self.identify.new_state(k_index[0] + 1 if k_index else None)
            return self.layout.encode("cluster", *k_index)
        action = self.identify.next_tap(obs, state["tapping"])
        if action is not None:
            return action
        j = self.identify.choose(obs, state["tapping"]["k"])
        _, _, levels = sequence_from_slots(*candidate_slots(obs, j))
        return self.layout.encode("grasp", j, grasp_level_from_taps(levels))
