"""Radial tapping of one object at a random pose: the rollouts the touch encoder learns from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactofind_envs.base_env import TactoFindEnv
from tactofind_envs.tapping import GAMMA, TapBuffer, Tapper, tap_object_up

LOCALIZATION_NOISE = 0.01  # m per axis: the start estimate is a localized, not a true, centre


@dataclass
class TapRecord:
    points: np.ndarray  # (T, 3) float32, fingertip positions at contact, world frame, m
    finger: np.ndarray  # (T,) int64 in {0, 1, 2}
    tap: np.ndarray  # (T,) int64 tap level (0 = lowest)
    object_name: str
    displacement: float  # m, horizontal motion of the object during the tapping
    successful_taps: int


def tap_object(asset, seed: int, friction: float = 0.5, static_objects: bool = False,
               sensor_noise: float = 0.0, relocalize: bool = True, gamma: float = GAMMA) -> TapRecord:
    """Place ``asset`` alone in the bin at a random resting pose (seeded) and tap it up."""
    env = TactoFindEnv(num_objects=1, object_set=[asset], friction=friction,
                       static_objects=static_objects, sensor_noise=sensor_noise)
    env.reset_scene(seed=int(seed))
    start = env.initial_object_positions[0, :2] + env.np_random.normal(0, LOCALIZATION_NOISE, 2)
    buffer = tap_object_up(Tapper(env.controller), TapBuffer(centre=start), relocalize, gamma)
    points, finger, tap = buffer.sequence()
    return TapRecord(points, finger.astype(np.int64), tap.astype(np.int64), asset.name,
                     float(env.object_displacements()[0]), buffer.successful_taps)
