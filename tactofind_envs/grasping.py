"""The caging grasp: close until all three fingertips touch with enough contact area, lift."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.controllers import Controller
from tactofind_envs.tapping import Tapper, closed_pose

GRASP_CLOSE_SPEED = 2.0  # rad/s
SQUEEZE_STEP = 0.06  # rad added to every J1 setpoint per squeeze
MAX_SQUEEZE = 0.24  # rad (physics_notes: +0.15-0.2 rad on J1 after contact lifts and holds)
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


def cage_and_lift(tapper: Tapper, center: np.ndarray, level: int) -> GraspAttempt:
    """Hand to ``center`` at tap ``level`` with open fingers, close, squeeze, lift and hold.

    Only what the robot senses decides: the squeeze grows until every tip reports at least
    MIN_CONTACT_AREA (or MAX_SQUEEZE is reached); the lift happens either way, and the task
    judges the outcome from the object's height.
    """
    ctl: Controller = tapper.ctl
    tapper.go_to(center, level)
    result = ctl.close_fingers(closed_pose(), speed=GRASP_CLOSE_SPEED)
    for _ in range(RECENTRE_TRIES):
        if not result.contact.all():
            break
        # Three contacts around the object: their centroid is a better center; close again.
        centroid = result.tips[:, :2].mean(axis=0)
        if np.linalg.norm(centroid - ctl.hand.mount_position(ctl.data)[:2]) < 0.003:
            break
        ctl.move_fingers(C.OPEN_FINGER_POSE)
        ctl.move_mount((centroid[0], centroid[1], ctl.mount_setpoint[2]))
        result = ctl.close_fingers(closed_pose(), speed=GRASP_CLOSE_SPEED)
    squeeze = 0.0
    area = ctl.hand.contact_area(ctl.data)
    while squeeze < MAX_SQUEEZE - 1e-9:
        squeeze += SQUEEZE_STEP
        setpoint = ctl.finger_setpoint.reshape(3, 3)
        setpoint[:, 1] += SQUEEZE_STEP
        ctl.finger_setpoint = setpoint.reshape(-1)
        ctl.hold(0.1)
        area = ctl.hand.contact_area(ctl.data)
        if squeeze >= MIN_SQUEEZE and np.all(area >= MIN_CONTACT_AREA):
            break
    caged = bool(result.contact.all() and np.all(area >= MIN_CONTACT_AREA))
    mount = ctl.hand.mount_position(ctl.data)
    ctl.move_mount((mount[0], mount[1], mount[2] + LIFT_HEIGHT), speed=LIFT_SPEED)
    tapper.level = None
    return GraspAttempt(caged, area)


def hold_lifted(controller: Controller, heights, rest: np.ndarray,
                seconds: float = HOLD_SECONDS) -> np.ndarray:
    """Hold for ``seconds``; which objects stayed at least SUCCESS_LIFT above ``rest`` the
    whole time (``heights()`` gives their current heights, checked every 50 ms)."""
    lifted = np.ones(len(rest), bool)
    for _ in range(int(round(seconds / 0.05))):
        controller.hold(0.05)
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
