"""Radial tapping of one object at a random pose, alone or among distractors: the rollouts the
touch encoder learns from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium.utils import seeding

from tactofind_envs.components import TapBuffer
from tactofind_envs.components.tap_memory import tap_object_up
from tactofind_envs.world.physics import PhysicsWorld
from tactofind_envs.world.scenarios import DEFAULT_SCENARIO
from tactofind_envs.world.settings import WorldSettings
from tactofind_envs.world.tapping import GAMMA

LOCALIZATION_NOISE = 0.01  # m per axis: the start estimate is a localized, not a true, center


@dataclass
class TapRecord:
    points: np.ndarray  # (T, 3) float32, fingertip positions at contact, world frame, m
    finger: np.ndarray  # (T,) int64 in {0, 1, 2}
    tap: np.ndarray  # (T,) int64 tap level (0 = lowest)
    object_name: str
    displacement: float  # m, horizontal motion of the object during the tapping
    successful_taps: int


def tap_object(asset, seed: int, friction: float = 0.5, static_objects: bool = False,
               sensor_noise: float = 0.0, relocalize: bool = True, gamma: float = GAMMA,
               distractors: tuple = (), scenario: str = DEFAULT_SCENARIO) -> TapRecord:
    """Place ``asset`` in the bin at a random resting pose (seeded), with ``distractors``
    (other assets) placed around it as in a task's bin, and tap ``asset`` up. The world is
    ``scenario``'s (default ``assumed-real``: latency, no force guard; see
    ``tactofind_envs.world.scenarios``), with the keywords overriding it; the object count is
    always the asset and its distractors."""
    assets = (asset, *distractors)
    settings = WorldSettings.from_keywords(
        scenario, {"num_objects": len(assets), "friction": friction,
                   "static_objects": static_objects, "sensor_noise": sensor_noise}, {})
    world = PhysicsWorld(settings, assets)
    rng, _ = seeding.np_random(int(seed))
    world.reset(rng, {"objects": [a.name for a in assets]} if distractors else None)
    start = world.initial_object_positions[0, :2] + rng.normal(0, LOCALIZATION_NOISE, 2)
    buffer = tap_object_up(world, TapBuffer(center=start), relocalize, gamma)
    points, finger, tap = buffer.sequence()
    return TapRecord(points, finger.astype(np.int64), tap.astype(np.int64), asset.name,
                     float(world.object_displacements()[0]), buffer.successful_taps)
