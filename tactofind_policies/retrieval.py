"""The full TactoFind pipeline on Retrieve-v1: probe, cluster, tap and identify, grasp."""

from __future__ import annotations

import numpy as np

from tactofind_envs.actions import ActionLayout
from tactofind_policies.base import ScriptedPolicy
from tactofind_policies.grasping import DEFAULT_GRASP_LEVEL, grasp_level_from_taps
from tactofind_policies.identification import (
    TappingIdentifyPolicy,
    candidate_slots,
    sequence_from_slots,
)
from tactofind_policies.localization import answer_k, check_k_rule


class RetrievePolicy(ScriptedPolicy):
    """Grid-probe every cell, cluster, tap every candidate (with relocalization), grasp the
    candidate most similar to the target at ``grasp_level`` (None: at 40 % of the height its
    taps touched, the high_grasp rule; see tactofind_policies.grasping). With K hidden the
    cluster action answers estimate_num_objects of the map by ``k_rule``."""

    def __init__(self, layout: ActionLayout, num_candidates: int, matcher=None,
                 relocalize: bool = True, grasp_level: int | None = DEFAULT_GRASP_LEVEL,
                 cell_size: float = 0.05, k_rule: str = "area"):
        super().__init__()
        self.layout = layout
        self.grasp_level = grasp_level
        self.cell_size = cell_size  # the probing grid's, for K when it is not given
        self.k_rule = check_k_rule(k_rule)
        self.identify = TappingIdentifyPolicy(layout, num_candidates, matcher, relocalize)

    def new_state(self):
        return {"clustered": False, "tapping": None}

    def act(self, obs, state) -> int:
        unprobed = np.flatnonzero(obs["probed"] < 0.5)
        if len(unprobed):
            return self.layout.encode("probe", int(unprobed[0]))
        if not state["clustered"]:
            state["clustered"] = True
            k_index = answer_k(self.layout, "cluster", obs, self.cell_size, self.k_rule)
            state["tapping"] = self.identify.new_state(k_index[0] + 1 if k_index else None)
            return self.layout.encode("cluster", *k_index)
        action = self.identify.next_tap(obs, state["tapping"])
        if action is not None:
            return action
        j = self.identify.choose(obs, state["tapping"]["k"])
        level = self.grasp_level
        if level is None:
            _, _, levels = sequence_from_slots(*candidate_slots(obs, j))
            level = grasp_level_from_taps(levels)
        return self.layout.encode("grasp", j, level)
