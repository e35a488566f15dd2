"""Touch similarity as an observation feature, so an agent can decide which candidate is the target.

Identify-v1 and Retrieve-v1 observe raw contact points in the world frame: the target's taken at
the bin center, each candidate's wherever it stands. Comparing them is what the paper's touch
encoder does, and an MLP policy cannot learn that comparison from reward alone. The
``TouchSimilarity`` wrapper adds ``candidate_similarity`` (N): the cosine between each
candidate's embedding and the target's (0 while a candidate has no contact point), and
``candidate_similarity_gap`` (N), each similarity minus the largest, so the best candidate reads
0 and a policy's "declare the most similar" is one linear unit rather than an argmax it must
build from five inputs among the observation's 1,600. It is a pure
function of the observation (``SimilarityFeatures``), so a trained agent gets the same feature
at ``predict()`` time from the same code (``tactofind_policies.learned``).

Two matchers give the similarity: ``"encoder"``, the shipped touch encoder (the scripted
policy's), and ``"histogram"``, the non-learned radial-histogram matcher (the default for
training: it costs 0.03 ms per sequence where the encoder costs 2.5-3 ms on one core, which
would hold a 1M-step training run to about 250 steps/s). Embeddings are cached per touch
sequence: a step re-embeds only the candidate whose contacts changed.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tactofind_envs.components.tap_memory import SLOTS
from tactofind_policies.rl.config import MATCHERS  # their home: the light config

KEY = "candidate_similarity"
GAP_KEY = "candidate_similarity_gap"  # each similarity minus the largest (0 for the best)


def make_matcher(name: str):
    """The similarity matcher called ``name`` (one of MATCHERS)."""
    if name == "encoder":
        from tactofind_policies.identification import default_matcher

        return default_matcher()
    if name == "histogram":
        from tactofind_policies.encoder import RadialHistogramMatcher

        return RadialHistogramMatcher()
    raise ValueError(f"similarity matcher {name!r} is not one of {MATCHERS}")


class SimilarityFeatures:
    """``add(obs)``: the observation with ``candidate_similarity`` added (see the module)."""

    def __init__(self, matcher="histogram"):
        self.matcher = make_matcher(matcher) if isinstance(matcher, str) else matcher
        self._cache: dict[bytes, np.ndarray] = {}

    def _embed(self, points: np.ndarray, mask: np.ndarray) -> np.ndarray | None:
        from tactofind_policies.identification import sequence_from_slots

        if not np.any(mask > 0.5):
            return None
        key = points.tobytes() + mask.tobytes()
        if key not in self._cache:
            if len(self._cache) > 4096:  # a long run sees endless sequences; keep it bounded
                self._cache.clear()
            self._cache[key] = self.matcher.embed(*sequence_from_slots(points, mask))
        return self._cache[key]

    def similarity(self, obs: dict) -> np.ndarray:
        """(N,) float32 cosine of each candidate's embedding with the target's."""
        n = len(obs["candidate_mask"]) // SLOTS
        out = np.zeros(n, np.float32)
        target = self._embed(np.asarray(obs["target_points"]), np.asarray(obs["target_mask"]))
        if target is None:
            return out
        points = np.asarray(obs["candidate_points"]).reshape(n, SLOTS * 3)
        masks = np.asarray(obs["candidate_mask"]).reshape(n, SLOTS)
        for j in range(n):
            z = self._embed(points[j], masks[j])
            if z is not None:
                out[j] = float(np.dot(target, z))
        return out

    def add(self, obs: dict) -> dict:
        if obs["candidate_mask"].ndim > 1:  # a batch (vector env, predict on many obs)
            sims = np.stack([self.similarity({k: v[i] for k, v in obs.items()})
                             for i in range(len(obs["candidate_mask"]))])
        else:
            sims = self.similarity(obs)
        gap = (sims - sims.max(axis=-1, keepdims=True)).astype(np.float32)
        return {**obs, KEY: sims, GAP_KEY: gap}


def similarity_space(observation_space: spaces.Dict) -> spaces.Dict:
    n = observation_space["candidate_mask"].shape[0] // SLOTS
    return spaces.Dict({**observation_space.spaces,
                        KEY: spaces.Box(-1.0, 1.0, (n,), np.float32),
                        GAP_KEY: spaces.Box(-2.0, 0.0, (n,), np.float32)})


class TouchSimilarity(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Adds ``candidate_similarity`` to Identify-v1 / Retrieve-v1 observations (see the module)."""

    def __init__(self, env: gym.Env, matcher="histogram"):
        gym.utils.RecordConstructorArgs.__init__(self, matcher=matcher)
        gym.ObservationWrapper.__init__(self, env)
        if "candidate_mask" not in env.observation_space.spaces:
            raise ValueError(f"TouchSimilarity needs an observation with 'candidate_mask' "
                             f"(Identify-v1, Retrieve-v1); got keys {list(env.observation_space)}")
        self.features = SimilarityFeatures(matcher)
        self.observation_space = similarity_space(env.observation_space)

    def observation(self, observation: dict) -> dict:
        return self.features.add(observation)

    def action_masks(self):  # MaskablePPO reads the masks through the wrapper
        return self.env.unwrapped.action_masks()


FEATURES = {"Identify-v1": TouchSimilarity, "Retrieve-v1": TouchSimilarity}


def wrap_features(env: gym.Env, task: str, matcher: str = "histogram") -> gym.Env:
    """The task's feature wrapper, if it has one (the harness and learned policies agree)."""
    wrapper = FEATURES.get(task.split("/")[-1])
    return wrapper(env, matcher) if wrapper else env
