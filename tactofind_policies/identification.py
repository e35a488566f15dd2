"""Identification: radial tapping of every candidate, then naming the most similar one."""

from __future__ import annotations

import numpy as np

from tactofind_envs.actions import ActionLayout
from tactofind_envs.components import TapProgress
from tactofind_envs.components.tap_memory import SLOTS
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


def candidate_slots(obs, j: int):
    """Candidate j's (points, mask) slot buffers from an Identify/Retrieve observation."""
    return (obs["candidate_points"][j * SLOTS * 3:(j + 1) * SLOTS * 3],
            obs["candidate_mask"][j * SLOTS:(j + 1) * SLOTS])


def most_similar(matcher, target, candidates) -> tuple[int, np.ndarray]:
    z_target = matcher.embed(*target)
    scores = np.array([float(np.dot(z_target, matcher.embed(*c))) for c in candidates])
    return int(np.argmax(scores)), scores


class TappingIdentifyPolicy(ScriptedPolicy):
    """Tap each candidate level by level under the paper's rule (TapProgress, the env's own),
    relocalizing after every tap that touched (unless ``relocalize=False``), then declare the
    candidate whose touch sequence embeds closest (cosine) to the target's.

    ``layout`` is the env's ActionLayout (segments ``tap``, ``relocalize`` and, for
    Identify-v1, ``declare``). ``choose(obs)`` names the best candidate without acting on it
    (Retrieve-v1 grasps it instead of declaring it).
    """

    def __init__(self, layout: ActionLayout, num_candidates: int, matcher=None,
                 relocalize: bool = True):
        super().__init__()
        self.layout = layout
        self.k = num_candidates
        self.matcher = matcher if matcher is not None else default_matcher()
        self.relocalize = relocalize
        self.last_scores: np.ndarray | None = None
        self.last_choice: int | None = None

    def new_state(self, k: int | None = None):
        """``k``: candidates to tap (default: all the layout has)."""
        return {"j": 0, "progress": TapProgress(), "pending": False, "k": k or self.k}

    def act(self, obs, state) -> int:
        action = self.next_tap(obs, state)
        return self.layout.encode("declare", self.choose(obs)) if action is None else action

    def next_tap(self, obs, state) -> int | None:
        """The next tap or relocalize action, or None when every candidate is tapped."""
        if state["pending"]:  # this observation shows the outcome of our last tap
            state["pending"] = False
            tapped = state["j"]
            touched = bool(obs["contact"].any())
            if state["progress"].after_tap(touched):
                state.update(j=state["j"] + 1, progress=TapProgress())
            if touched and self.relocalize:
                return self.layout.encode("relocalize", tapped)
        if state["j"] >= state["k"]:
            return None
        state["pending"] = True
        return self.layout.encode("tap", state["j"], state["progress"].level)

    def choose(self, obs, k: int | None = None) -> int:
        """The candidate (of the first ``k``) whose touch sequence is most like the target's."""
        target = sequence_from_slots(obs["target_points"], obs["target_mask"])
        candidates = [sequence_from_slots(*candidate_slots(obs, j)) for j in range(k or self.k)]
        self.last_choice, self.last_scores = most_similar(self.matcher, target, candidates)
        return self.last_choice
