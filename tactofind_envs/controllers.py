"""Guarded-move controllers: the macro motions of the paper's system, run through actuators.

Every move advances physics one substep at a time and reads the fingertip contacts after each
substep (``mj_step(nstep=n)`` would only leave the last substep's sensor values), so a probe stops
on the first touch. The mount follows a setpoint that moves at a limited speed, with velocity
feed-forward (ctrl = setpoint + kv/kp * v) so a PD servo of finite gain tracks it within a
fraction of a millimetre; fingers follow joint setpoints swept at a limited angular speed, and a
finger that touches is held where it touched (setpoint = measured angle).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.hand import Hand

MOUNT_SPEED = 0.40  # m/s, free moves above the objects (speed limit of the stand-in arm)
MOUNT_ACCEL = 4.0  # m/s^2, setpoints ramp their speed up and down (no velocity steps)
PROBE_SPEED = 0.15  # m/s, guarded descents (physics_notes: 0.5 mm overtravel at 10 cm/s)
YAW_SPEED = 1.5  # rad/s
FINGER_SPEED = 6.0  # rad/s, unguarded finger moves (opening, pre-shaping)
TAP_SPEED = 2.0  # rad/s, guarded finger closing (physics_notes: < 0.04 mm push per tap)
TABLE_MARGIN = 0.003  # m, a descent stops with the tips this far above the table
POSITION_TOL = 0.001  # m, a free move has arrived when the mount is this close
ANGLE_TOL = 0.02  # rad
SETTLE_TIME = 0.25  # s, longest wait for the servos to settle after a setpoint arrives
# The arm's protective stop: a guarded mount move also stops when the external vertical load on
# the mount (joint-torque sensing, as a UR5e has) exceeds this. It catches an object met by an
# unsensed part of the hand (a servo) before the hand pushes it away.
FORCE_GUARD_N = 2.0
PHYSICS_CHECK_EVERY = 40  # substeps between checks for MuJoCo warnings inside a move


class PhysicsError(RuntimeError):
    """The simulation became invalid (MuJoCo warning or non-finite state)."""


@dataclass
class ContactResult:
    """Outcome of a guarded move: which fingers touched, and where the tips were then."""

    contact: np.ndarray  # (3,) bool
    tips: np.ndarray  # (3, 3) tip positions at each finger's first contact (else at the end)
    stopped_on_contact: bool  # a fingertip touch or the mount's force guard stopped the move
    force_stop: bool = False  # the force guard (not a fingertip) stopped it
    area: np.ndarray | None = None  # (3,) contact-area proxy when the move ended, cm^2


_WARNINGS = np.array([
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_CONTACTFULL,
    mujoco.mjtWarning.mjWARN_CNSTRFULL,
], dtype=int)


class Controller:
    """Runs guarded moves on one model/data pair.

    ``contacts(data) -> (3,) bool`` is the robot's binary contact reading (the env adds sensor
    noise there); ``on_substep()`` is called after every physics substep (frame capture).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        hand: Hand,
        contacts: Callable[[mujoco.MjData], np.ndarray],
        on_substep: Callable[[], None] | None = None,
    ):
        self.model, self.data, self.hand = model, data, hand
        self.contacts = contacts
        self.on_substep = on_substep
        self.dt = model.opt.timestep
        self.substeps = 0
        # setpoints start at the actuator targets the env put in data.ctrl
        self.mount_setpoint = self.data.ctrl[self.hand.mount_act].copy()
        self.finger_setpoint = self.data.ctrl[self.hand.finger_act].reshape(-1).copy()

    def _apply(self, mount_velocity: np.ndarray | None = None) -> None:
        ctrl = self.data.ctrl
        lead = np.zeros(4) if mount_velocity is None else self.hand.mount_lead * mount_velocity
        lead[3] = 0.0  # the yaw servo is a plain position actuator with its own kv
        ctrl[self.hand.mount_act] = self.mount_setpoint + lead
        ctrl[self.hand.finger_act.reshape(-1)] = self.finger_setpoint

    def substep(self) -> None:
        mujoco.mj_step(self.model, self.data)
        self.substeps += 1
        if self.substeps % PHYSICS_CHECK_EVERY == 0:  # a blow-up ends a long move early
            self.check_physics()
        if self.on_substep is not None:
            self.on_substep()

    def check_physics(self) -> None:
        counts = self.data.warning.number
        if counts[_WARNINGS].any():
            first = _WARNINGS[np.flatnonzero(counts[_WARNINGS])[0]]
            raise PhysicsError(f"MuJoCo warning {mujoco.mjtWarning(first).name} at t={self.data.time:.3f}s")
        # a NaN or inf anywhere makes the sums non-finite (cheaper than two isfinite scans)
        if not np.isfinite(self.data.qpos.sum() + self.data.qvel.sum()):
            raise PhysicsError(f"non-finite state at t={self.data.time:.3f}s")

    def step_setpoints(self, delta: np.ndarray, nstep: int) -> None:
        """Joint control: move the 13 setpoints (mount x, y, z, yaw, nine finger joints) by
        ``delta``, clipped to the actuator ranges, and run ``nstep`` substeps in one mj_step.
        Contacts over those substeps are read back from the touch sensors' history."""
        low, high = self.hand.ctrl_low, self.hand.ctrl_high
        self.mount_setpoint = np.clip(self.mount_setpoint + delta[:4], low[:4], high[:4])
        self.finger_setpoint = np.clip(self.finger_setpoint + delta[4:], low[4:], high[4:])
        self._apply()
        mujoco.mj_step(self.model, self.data, nstep=nstep)
        self.substeps += nstep
        self.check_physics()

    def hold(self, seconds: float) -> None:
        """Keep all setpoints and let physics run."""
        self._apply()
        for _ in range(max(1, round(seconds / self.dt))):
            self.substep()
        self.check_physics()

    # -- mount ------------------------------------------------------------------------------
    def move_mount(
        self,
        xyz=None,
        yaw: float | None = None,
        speed: float = MOUNT_SPEED,
        guard: bool = False,
        timeout: float = 8.0,
    ) -> ContactResult:
        """Move the mount in a straight line to (x, y, z) [and yaw] at ``speed`` m/s.

        With ``guard`` the move stops on the first fingertip contact: the setpoint is set to the
        measured position and the mount holds there.
        """
        target = self.mount_setpoint.copy()
        if xyz is not None:
            target[:3] = xyz
        if yaw is not None:
            target[3] = yaw
        target = np.clip(target, self.hand.ctrl_low[:4], self.hand.ctrl_high[:4])
        yaw_step = YAW_SPEED * self.dt
        tips_at = self.hand.tip_positions(self.data)
        touched = np.zeros(C.NUM_FINGERS, bool)
        settle_steps = 0
        velocity = 0.0  # speed of the setpoint along the line, ramped by MOUNT_ACCEL
        for _ in range(int(timeout / self.dt)):
            delta = target - self.mount_setpoint
            dist = math.sqrt(delta[0] ** 2 + delta[1] ** 2 + delta[2] ** 2)
            velocity = min(speed, velocity + MOUNT_ACCEL * self.dt,
                           math.sqrt(2 * MOUNT_ACCEL * dist))
            step = velocity * self.dt
            move = delta.copy()
            if dist > step:
                move[:3] *= step / dist
            move[3] = min(max(delta[3], -yaw_step), yaw_step)
            self.mount_setpoint += move
            self._apply(move / self.dt)
            self.substep()
            if guard:
                touched = self.contacts(self.data)
                loaded = abs(self.data.qfrc_constraint[self.hand.dof_adr[2]]) > FORCE_GUARD_N
                if touched.any() or loaded:
                    tips_at = self.hand.tip_positions(self.data)
                    self.mount_setpoint = self.hand.mount_position(self.data)
                    self._apply()
                    self.check_physics()
                    return ContactResult(touched.copy(), tips_at, True, not touched.any(),
                                         self.hand.contact_area(self.data))
            if not move.any():
                settle_steps += 1
                err = self.hand.mount_position(self.data) - target
                arrived = np.linalg.norm(err[:3]) < POSITION_TOL and abs(err[3]) < ANGLE_TOL
                if arrived or settle_steps * self.dt > SETTLE_TIME:
                    break
        self._apply()
        self.check_physics()
        return ContactResult(touched, self.hand.tip_positions(self.data), False)

    def descend(self, speed: float = PROBE_SPEED, floor: float = 0.0) -> ContactResult:
        """Guarded descent: straight down until any fingertip touches, or the tips are
        ``TABLE_MARGIN`` above ``floor`` (the table top), whichever comes first."""
        lowest_tip = self.hand.tip_positions(self.data)[:, 2].min() - C.TIP_RADIUS
        mount = self.hand.mount_position(self.data)
        z_stop = mount[2] - (lowest_tip - floor - TABLE_MARGIN)
        return self.move_mount((mount[0], mount[1], z_stop), speed=speed, guard=True)

    # -- fingers ----------------------------------------------------------------------------
    def move_fingers(self, pose, speed: float = FINGER_SPEED, timeout: float = 2.0) -> None:
        """Unguarded move of all finger joints to ``pose`` ((3,) per finger or (3, 3))."""
        target = np.broadcast_to(np.asarray(pose, float), (3, 3)).reshape(-1)
        target = np.clip(target, self.hand.ctrl_low[4:], self.hand.ctrl_high[4:])
        step = speed * self.dt
        for _ in range(int(timeout / self.dt)):
            self.finger_setpoint += np.clip(target - self.finger_setpoint, -step, step)
            self._apply()
            self.substep()
            if np.array_equal(self.finger_setpoint, target):
                err = np.abs(self.hand.finger_joints(self.data).reshape(-1) - target)
                if err.max() < ANGLE_TOL:
                    break
        self.check_physics()

    def close_fingers(
        self, closed_pose, speed: float = TAP_SPEED, timeout: float = 2.0
    ) -> ContactResult:
        """Sweep every finger towards ``closed_pose``; each finger stops on its own first contact
        and is held there. Ends when every finger touched or reached the closed pose."""
        target = np.broadcast_to(np.asarray(closed_pose, float), (3, 3)).reshape(3, 3)
        target = np.clip(target, self.hand.ctrl_low[4:].reshape(3, 3), self.hand.ctrl_high[4:].reshape(3, 3))
        setpoint = self.finger_setpoint.reshape(3, 3)
        step = speed * self.dt
        touched = np.zeros(C.NUM_FINGERS, bool)
        tips_at = self.hand.tip_positions(self.data)
        done_since = None
        for i in range(int(timeout / self.dt)):
            active = ~touched
            setpoint[active] += np.clip(target[active] - setpoint[active], -step, step)
            self._apply()
            self.substep()
            now = self.contacts(self.data) & active
            if now.any():
                tips = self.hand.tip_positions(self.data)
                q = self.hand.finger_joints(self.data)
                tips_at[now] = tips[now]
                setpoint[now] = q[now]
                touched |= now
                self._apply()
            if touched.all():
                break
            reached = np.all(setpoint[~touched] == target[~touched])
            if reached:
                done_since = i if done_since is None else done_since
                if (i - done_since) * self.dt > 0.1:
                    break
        self.finger_setpoint = setpoint.reshape(-1)
        self.check_physics()
        untouched = ~touched
        tips_at[untouched] = self.hand.tip_positions(self.data)[untouched]
        return ContactResult(touched, tips_at, bool(touched.any()), False,
                             self.hand.contact_area(self.data))
