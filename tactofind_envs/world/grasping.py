"""The caging grasp: close until all three fingertips touch with enough contact area, lift."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world.tapping import Tapper, closed_pose

GRASP_CLOSE_SPEED = 2.0  # rad/s
SQUEEZE_STEP = 0.06  # rad added to every J1 setpoint per squeeze
MAX_SQUEEZE = 0.24  # rad (measured: +0.15-0.2 rad on J1 after contact lifts and holds)
MIN_SQUEEZE = 0.12  # rad, always squeezed at least this much past first contact
MIN_CONTACT_AREA = 0.02  # cm^2 per fingertip, "a sufficient amount of contact area"
LIFT_HEIGHT = 0.15  # m
LIFT_SPEED = 0.10  # m/s
HOLD_SECONDS = 1.0
SUCCESS_LIFT = 0.10  # m above the resting height, held for HOLD_SECONDS
RECENTRE_TRIES = 2  # re-center on the contact centroid and close again, at most this often


@dataclass
class GraspAttempt:
    caged: bool  # all three fingertips touched with enough contact area before the lift
    contact_area: np.ndarray  # (3,) cm^2 when the lift started
    surface_tilt: float  # deg, ground truth when the lift started (see surface_tilt)


def cage_and_lift(tapper: Tapper, center: np.ndarray, level: int, squeeze: float | None,
                  tilt_now: Callable[[], float]) -> GraspAttempt:
    """Hand to ``center`` at tap ``level`` with open fingers, close, squeeze, lift.

    Written once against the motion interface (``tapper.motion``). Only what the robot senses
    decides. With ``squeeze`` None (the adaptive rule) the squeeze grows by SQUEEZE_STEP until
    every tip reports at least MIN_CONTACT_AREA past MIN_SQUEEZE (or MAX_SQUEEZE is reached);
    that area comes early, so most grasps lift at 0.12 rad, 0.6 N m per J1, and heavy or
    tapered objects slip out (``tactofind.bench.grasp``). A number (rad) squeezes every J1
    that far past first contact, in SQUEEZE_STEP steps. ``tilt_now()`` gives the surface tilt
    under the tips when the lift starts (ground truth, for diagnosis). The lift happens
    either way; the world's lift judge decides the outcome.
    """
    motion = tapper.motion
    tapper.go_to(center, level)
    result = motion.close_fingers(closed_pose(), speed=GRASP_CLOSE_SPEED)
    for _ in range(RECENTRE_TRIES):
        if not result.contact.all():
            break
        # Three contacts around the object: their centroid is a better center; close again.
        centroid = result.tips[:, :2].mean(axis=0)
        if np.linalg.norm(centroid - motion.mount_position()[:2]) < 0.003:
            break
        motion.move_fingers(C.OPEN_FINGER_POSE)
        motion.move_mount((centroid[0], centroid[1], motion.mount_setpoint[2]))
        result = motion.close_fingers(closed_pose(), speed=GRASP_CLOSE_SPEED)
    squeezed = 0.0
    area = motion.contact_area()
    limit = MAX_SQUEEZE if squeeze is None else squeeze
    while squeezed < limit - 1e-9:
        step = min(SQUEEZE_STEP, limit - squeezed)
        squeezed += step
        motion.tighten(step)
        motion.hold(0.1)
        area = motion.contact_area()
        if squeeze is None and squeezed >= MIN_SQUEEZE and np.all(area >= MIN_CONTACT_AREA):
            break
    caged = bool(result.contact.all() and np.all(area >= MIN_CONTACT_AREA))
    tilt = tilt_now()
    mount = motion.mount_position()
    motion.move_mount((mount[0], mount[1], mount[2] + LIFT_HEIGHT), speed=LIFT_SPEED)
    tapper.level = None
    return GraspAttempt(caged, area, tilt)


def surface_tilt(model: mujoco.MjModel, data: mujoco.MjData, tip_geoms: np.ndarray) -> float:
    """Steepest upward tilt (deg) of an object's surface under a fingertip now: the elevation
    of the object's outward contact normal above the horizontal, the largest over every
    tip-object contact; NaN when no tip touches an object.

    Ground truth, for diagnosis only (the robot cannot read it). A frictional pinch lifts a
    surface tilted up by theta only if mu > tan(theta): a cone gripped at 30 deg with mu 0.5
    squirts out whatever the squeeze. Objects are the bodies off the world body that do not
    belong to the hand.
    """
    hand_root = model.body_rootid[model.geom_bodyid[tip_geoms[0]]]
    steepest = -np.inf
    for i in range(data.ncon):
        g1, g2 = data.contact.geom[i]
        if g1 in tip_geoms:
            other, sign = g2, -1.0  # the frame's normal points from geom1 (the tip) outwards
        elif g2 in tip_geoms:
            other, sign = g1, 1.0
        else:
            continue
        body = model.geom_bodyid[other]
        if body == 0 or model.body_rootid[body] == hand_root:
            continue  # the table, the bin or the hand itself
        up = sign * float(data.contact.frame[i, 2])
        steepest = max(steepest, math.degrees(math.asin(min(1.0, max(-1.0, up)))))
    return float("nan") if steepest == -np.inf else steepest


def hold_lifted(motion, heights, rest: np.ndarray, seconds: float = HOLD_SECONDS) -> np.ndarray:
    """Hold for ``seconds``; which objects stayed at least SUCCESS_LIFT above ``rest`` the
    whole time (``heights()`` gives their current heights, checked every 50 ms)."""
    lifted = np.ones(len(rest), bool)
    for _ in range(int(round(seconds / 0.05))):
        motion.hold(0.05)
        lifted &= heights() - rest >= SUCCESS_LIFT
    return lifted


class HoldTimer:
    """Joint control: has a lift lasted HOLD_SECONDS? Restarts whenever the lift drops."""

    def __init__(self):
        self.since: float | None = None

    def update(self, lifted: bool, now: float) -> bool:
        if not lifted:
            self.since = None
            return False
        if self.since is None:
            self.since = now
        return now - self.since >= HOLD_SECONDS - 1e-9
