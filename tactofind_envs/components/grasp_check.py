"""The grasp check (Grasp-v1's memory): rest heights, lift progress and the 1 s hold.

Success is the paper's: an object's center rises at least SUCCESS_LIFT (10 cm) above its
resting height and stays there for HOLD_SECONDS (1 s). Heights are ground truth: they score
the outcome and shape the reward, they never enter an observation.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from tactofind_envs import constants as C
from tactofind_envs.world.grasping import SUCCESS_LIFT, HoldTimer


class GraspCheck:
    """Lift of each object above its rest height, and which object has been held long enough.

    With ``observe_center`` the check also keeps the grasp's center estimate (Grasp-v1's
    ``center`` observation and shift actions).
    """

    def __init__(self, observe_center: bool = False):
        self.observe_center = observe_center
        self.center = np.zeros(2)
        self.rest_heights = np.zeros(0)
        self.timers: list[HoldTimer] = []
        self.potential = 0.0

    def reset(self, rest_heights: np.ndarray, center: np.ndarray | None = None) -> None:
        self.rest_heights = np.asarray(rest_heights, float).copy()
        if center is not None:
            self.center = np.asarray(center, float)
        self.timers = [HoldTimer() for _ in self.rest_heights]  # one hold per object
        self.potential = 0.0

    def space(self) -> dict[str, spaces.Box]:
        return {"center": spaces.Box(-1.0, 1.0, (2,), np.float32)} if self.observe_center else {}

    def observation(self) -> dict[str, np.ndarray]:
        return {"center": self.center.astype(np.float32)} if self.observe_center else {}

    def shift_center(self, delta) -> None:
        self.center = np.clip(self.center + delta, -C.BIN_HALF_SIZE, C.BIN_HALF_SIZE)

    def lifts(self, world) -> np.ndarray:
        """(K,) m, each object's height above its rest height."""
        return world.object_positions()[:, 2] - self.rest_heights

    def progress(self, world, index: int, weight: float) -> float:
        """Potential-based shaping: ``weight`` x the increase of min(lift, SUCCESS_LIFT)."""
        potential = weight * float(np.clip(self.lifts(world)[index], 0.0, SUCCESS_LIFT))
        delta, self.potential = potential - self.potential, potential
        return delta

    def held(self, world, now: float, only: int | None = None,
             prefer: int | None = None) -> int | None:
        """Joint control: an object lifted SUCCESS_LIFT for HOLD_SECONDS (each object's hold
        restarts whenever it drops), else None; ``prefer`` when it is among those held, else
        the lowest index held. ``only`` restricts the check to one object."""
        lifted = self.lifts(world) >= SUCCESS_LIFT
        if only is not None:
            lifted = np.where(np.arange(len(lifted)) == only, lifted, False)
        done = [timer.update(bool(up), now) for timer, up in zip(self.timers, lifted, strict=True)]
        return held_object(np.array(done, bool), prefer)


def held_object(lifted: np.ndarray, prefer: int | None = None) -> int | None:
    """The object a lift counts for: ``prefer`` (Retrieve's target) when it is among the
    ``lifted`` ones, whatever its index; else the lowest index lifted; None when none is."""
    if prefer is not None and lifted[prefer]:
        return int(prefer)
    return int(np.flatnonzero(lifted)[0]) if lifted.any() else None
