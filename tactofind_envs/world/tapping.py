"""Radial tapping (the paper's interaction for identification), as guarded finger moves.

One tap: with the hand centered on the object's estimated center and the fingers open, close all
fingers; each finger stops on its own first contact and its fingertip position is recorded;
then the fingers open again. Taps go up the object in steps of TAP_STEP. The memory of taps and
the level-by-level rule live in tactofind_envs.components.tap_memory.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs import paths
from tactofind_envs.world.controllers import TAP_SPEED

TAP_STEP = 0.01  # m between tap levels
TAP_BASE = 0.015  # m, lowest fingertip-center height of the lowest tap's sweep
MAX_LEVELS = 20  # levels 0..19 cover 1.5-20.5 cm, the tallest objects of the set
CLOSED_J1 = 0.04  # rad, fingertips meet 15 mm from the center line (open pose J2 kept)
GAMMA = 0.5  # smoothing of the relocalization update
APPROACH_SPEED = 0.15  # m/s, guarded descent to the first tap level
BLOCKED_SHIFT = 0.025  # m the center moves when an open fingertip lands on the object
BLOCKED_RETRIES = 2


OPEN_TIP_RADIUS = 0.11  # m, fingertip distance from the hand's axis in the open pose
FINGER_ANGLES = np.array([-np.pi / 3, np.pi / 3, np.pi])  # finger directions at yaw 0


def wall_safe_yaw(center: np.ndarray) -> float:
    """Hand yaw that keeps the open fingertips furthest inside the bin walls: near a wall the
    wall falls between two fingers instead of under one."""
    yaws = np.linspace(-np.pi / 3, np.pi / 3, 25)
    angles = yaws[:, None] + FINGER_ANGLES[None, :]
    tips = center[None, None, :] + OPEN_TIP_RADIUS * np.stack([np.cos(angles), np.sin(angles)], -1)
    reach = np.abs(tips).max(axis=(1, 2))
    return float(yaws[np.argmin(reach + 1e-3 * np.abs(yaws))])


@functools.lru_cache(maxsize=1)
def sweep_drop() -> float:
    """Mount height minus the lowest fingertip-center height during a closing sweep (m)."""
    model = mujoco.MjModel.from_xml_path(str(paths.xml_dir() / "dclaw.xml"))
    data = mujoco.MjData(model)
    z_mount = 0.5
    lowest = np.inf
    j1_index = [model.joint(f"{f}_j1").qposadr[0] for f in C.FINGERS]
    j2_index = [model.joint(f"{f}_j2").qposadr[0] for f in C.FINGERS]
    data.qpos[model.joint("dclaw_mount_z").qposadr[0]] = z_mount
    for j1 in np.linspace(C.OPEN_FINGER_POSE[1], CLOSED_J1, 60):
        data.qpos[j1_index] = j1
        data.qpos[j2_index] = C.OPEN_FINGER_POSE[2]
        mujoco.mj_kinematics(model, data)
        lowest = min(lowest, data.site(C.TIP_SITES[0]).xpos[2])
    return z_mount - lowest


def level_mount_z(level: int) -> float:
    return TAP_BASE + level * TAP_STEP + sweep_drop()


def closed_pose() -> np.ndarray:
    return np.array([C.OPEN_FINGER_POSE[0], CLOSED_J1, C.OPEN_FINGER_POSE[2]])


class Tapper:
    """Moves the hand for taps: to a level on a center, one guarded closing, open again.
    Written once against the motion interface (tactofind_envs.world.motion.Motion), so both
    backends tap by the same algorithm."""

    def __init__(self, motion):
        self.motion = motion
        self.level: int | None = None  # level the hand is at, None when lifted clear

    def lift_clear(self) -> None:
        """Open the fingers and lift the hand until its lowest tip is SAFE_TIP_HEIGHT up."""
        motion = self.motion
        mount = motion.mount_position()
        tips = motion.tip_positions()[:, 2].min() - C.TIP_RADIUS
        motion.move_fingers(C.OPEN_FINGER_POSE)
        motion.move_mount((mount[0], mount[1], mount[2] + C.SAFE_TIP_HEIGHT - tips))
        self.level = None

    def go_to(self, center: np.ndarray, level: int) -> np.ndarray:
        """Hand over ``center`` with the fingers open at tap ``level``: a lift and a guarded
        descent when coming from elsewhere, a short move when already beside the object.

        A descent blocked by a touch (an open fingertip landed on the object's top: the
        object reaches further that way) lifts 1 cm, moves the center BLOCKED_SHIFT towards
        the touching fingers and tries again. Returns the center the hand ended on.
        """
        motion = self.motion
        z = level_mount_z(level)
        center = np.asarray(center, float).copy()
        mount = motion.mount_position()
        if self.level is None or np.linalg.norm(mount[:2] - center) > 0.03:
            self.lift_clear()
            motion.move_mount((center[0], center[1], motion.mount_setpoint[2]),
                              yaw=wall_safe_yaw(center))
        for _ in range(BLOCKED_RETRIES + 1):
            descending = z < motion.mount_position()[2] - 0.002
            result = motion.move_mount((center[0], center[1], z), speed=APPROACH_SPEED,
                                       guard=descending)
            if not (descending and result.contact.any()):
                break  # arrived (or a force or deflection guard stopped it: stay there)
            away = result.tips[result.contact, :2].mean(axis=0) - center
            center = center + BLOCKED_SHIFT * away / max(np.linalg.norm(away), 1e-6)
            here = motion.mount_position()
            motion.move_mount((here[0], here[1], here[2] + 0.01))
            motion.move_mount((center[0], center[1], here[2] + 0.01))
        self.level = level
        return center

    def tap(self):
        """Close until each finger touches, open again; returns the closing's ContactResult
        (contacts, tip positions at contact, contact area before opening)."""
        result = self.motion.close_fingers(closed_pose(), speed=TAP_SPEED)
        self.motion.move_fingers(C.OPEN_FINGER_POSE)
        return result
