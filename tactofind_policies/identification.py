"""Identification: radial tapping of every candidate, then naming the most similar one."""

from __future__ import annotations

import numpy as np

from tactofind_envs.tapping import MAX_LEVELS
from tactofind_policies.base import ScriptedPolicy


def default_matcher():
    """The shipped touch encoder, or the non-learned radial-histogram matcher without it."""
    from tactofind_policies.encoder import DEFAULT_WEIGHTS, RadialHistogramMatcher, load_encoder

    if DEFAULT_WEIGHTS.exists():
        return load_encoder()
    return RadialHistogramMatcher()


def sequence_from_slots(points: np.ndarray, mask: np.ndarray):
    """Slot buffers (60 x 3 points, 60 mask) to the encoder's (points, finger, tap)."""
    slots = np.flatnonzero(np.asarray(mask) > 0.5)
    return np.asarray(points).reshape(-1, 3)[slots].astype(np.float32), slots % 3, slots // 3


def most_similar(matcher, target, candidates) -> tuple[int, np.ndarray]:
    z_target = matcher.embed(*target)
    scores = np.array([float(np.dot(z_target, matcher.embed(*c))) for c in candidates])
    return int(np.argmax(scores)), scores


class TappingIdentifyPolicy(ScriptedPolicy):
    """Tap each candidate level by level until a tap finds nothing above the last contact,
    relocalizing after every tap that touched (unless ``relocalize=False``), then declare the
    candidate whose touch sequence embeds closest (cosine) to the target's."""

    def __init__(self, num_candidates: int, matcher=None, relocalize: bool = True,
                 offset: int = 0):
        super().__init__()
        self.k = num_candidates
        self.offset = offset  # index of the first tap action (Retrieve-v0 puts probes first)
        self.matcher = matcher if matcher is not None else default_matcher()
        self.relocalize = relocalize
        self.last_scores = None

    def new_state(self):
        return {"j": 0, "level": 0, "seen": False, "pending": False}

    # action layout of Identify-v0
    def tap_action(self, j, level):
        return self.offset + j * MAX_LEVELS + level

    def relocalize_action(self, j):
        return self.offset + self.k * MAX_LEVELS + j

    def declare_action(self, j):
        return self.offset + self.k * (MAX_LEVELS + 1) + j

    def candidate_slots(self, obs, j):
        n = MAX_LEVELS * 3
        return obs["candidate_points"][j * n * 3:(j + 1) * n * 3], obs["candidate_mask"][j * n:(j + 1) * n]

    def act(self, obs, state) -> int:
        if state["pending"]:  # this observation shows the outcome of our last tap
            state["pending"] = False
            tapped = state["j"]
            touched = bool(obs["contact"].any())
            state["seen"] |= touched
            state["level"] += 1
            top_found = not touched and (state["seen"] or state["level"] >= 3)
            if top_found or state["level"] >= MAX_LEVELS:
                state.update(j=state["j"] + 1, level=0, seen=False)
            if touched and self.relocalize:
                return self.relocalize_action(tapped)
        if state["j"] >= self.k:
            return self.declare(obs)
        state["pending"] = True
        return self.tap_action(state["j"], state["level"])

    def declare(self, obs) -> int:
        target = sequence_from_slots(obs["target_points"], obs["target_mask"])
        candidates = [sequence_from_slots(*self.candidate_slots(obs, j)) for j in range(self.k)]
        best, self.last_scores = most_similar(self.matcher, target, candidates)
        self.last_choice = best
        return self.declare_action(best)
