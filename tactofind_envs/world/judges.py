"""Lift judges: how a World decides, after the shared caging grasp, which objects were held.

``HeldLift`` (physics): hold the lift and watch the objects' heights (ground truth).
``TiltRule`` (the kinematic twin, where nothing moves): a caging grasp on one object holds it
when no tip sits on a surface tilted upwards by more than friction allows. Both also give
the surface tilt under the tips when the lift began (ground truth, for diagnosis only).
"""

from __future__ import annotations

import math

import numpy as np

from tactofind_envs.world.grasping import HOLD_SECONDS, hold_lifted, surface_tilt
from tactofind_envs.world.settings import tip_object_friction

# A caging grasp lifts when no tip sits on a surface tilted upwards by more than friction
# allows, less this margin (the squeeze of a position-servoed finger is weak): fitted on 84
# grasps against physics (seeds 3000..3013, both scenarios; benchmarks/results/twin.md
# measures it on the evaluation seeds): vertical and overhanging contacts hold at mu 0.5,
# up to ~17 deg of upward tilt at mu 1.0.
GRASP_TILT_OFFSET = 0.4


class HeldLift:
    """Physics: the objects that stayed SUCCESS_LIFT up for the whole hold."""

    def surface_tilt(self, bin_scene, motion) -> float:
        return surface_tilt(bin_scene.model, bin_scene.data, bin_scene.hand.tip_geoms)

    def judge(self, bin_scene, motion, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(contacts (3,) when the lift ended, held (K,)) after holding the lift."""
        contact = bin_scene.reported().contact.copy()
        lifted = hold_lifted(motion, lambda: bin_scene.object_positions()[:, 2], rest)
        return contact, lifted


class TiltRule:
    """The twin: held when all three tips touched one object and no contact's surface faces
    upwards more than ``tilt_limit()`` (the z of the object's outward normal there); the
    contacts are those of the last closing (``GeometricMotion.last_close``)."""

    def __init__(self, settings):
        self.settings = settings

    def tilt_limit(self) -> float:
        """Largest upward tilt of the surface under a caging tip (the z component of the
        object's outward normal there) that still lifts: sin(atan(mu)) - GRASP_TILT_OFFSET
        for the tip-object friction mu (the larger of tip and object friction, as MuJoCo
        pairs them; the object's when tips follow it)."""
        mu = tip_object_friction(self.settings.friction, self.settings.tip_friction)
        return math.sin(math.atan(mu)) - GRASP_TILT_OFFSET

    def surface_tilt(self, bin_scene, motion) -> float:
        touch = motion.last_close
        on_object = touch.contact & (touch.objects >= 0)
        if not on_object.any():
            return float("nan")
        return float(np.degrees(np.arcsin(np.clip(touch.normals[on_object, 2], -1, 1))).max())

    def judge(self, bin_scene, motion, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``rest`` has no effect: nothing moves, so the rule decides which object would
        have been held."""
        touch = motion.last_close
        lifted = np.zeros(len(bin_scene.objects), bool)
        one_object = touch.objects[0] >= 0 and np.all(touch.objects == touch.objects[0])
        if touch.contact.all() and one_object:
            lifted[int(touch.objects[0])] = bool(touch.normals[:, 2].max() <= self.tilt_limit())
        motion.hold(HOLD_SECONDS)
        return touch.contact & lifted.any(), lifted
