"""Guarded-move controllers: the macro motions of the paper's system, run through actuators.

Every move advances physics one substep at a time (the setpoints ramp per substep); the
sensing model, whose camera takes a reading once per frame, is advanced when a frame or a
delivery is due, and holds run ``mj_step(nstep=...)`` from frame to frame. A guarded move stops
on the first reading that reports a touch, when that reading arrives. The mount follows a
setpoint that moves at a limited speed, with velocity feed-forward (ctrl = setpoint + kv/kp * v)
so a PD servo of finite gain tracks it within a fraction of a millimetre; fingers follow joint
setpoints swept at a limited angular speed.

What stops a guarded move is what the robot senses: the sensing model's contact readings, taken
per camera frame and arriving ``contact_latency`` late (tactofind_envs.world.sensing), and
optionally the arm's protective stop on a noisy estimate of the load on the wrist
(``force_guard``), and optionally a stop on the fingers' own joint readings
(``deflection_guard``). Once a stop is known the setpoint decelerates at ``stop_deceleration``
(m/s^2; fingers at that over FINGER_LEVER rad/s^2) and holds where it came to rest; with an
infinite deceleration it holds where the hand is at that moment. Guarded speeds are capped so
that a stop travels at most ``overtravel_budget`` past first contact (StopRule.capped): the
slower, gentler probing a robot with a late sensor needs.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world.free_air import FreeAir
from tactofind_envs.world.hand import Hand

MOUNT_SPEED = 0.40  # m/s, free moves above the objects (speed limit of the stand-in arm)
MOUNT_ACCEL = 4.0  # m/s^2, setpoints ramp their speed up and down (no velocity steps)
PROBE_SPEED = 0.15  # m/s, guarded descents (measured: 0.5 mm overtravel at 10 cm/s)
YAW_SPEED = 1.5  # rad/s
FINGER_SPEED = 6.0  # rad/s, unguarded finger moves (opening, pre-shaping)
TAP_SPEED = 2.0  # rad/s, guarded finger closing (measured: < 0.04 mm push per tap)
TABLE_MARGIN = 0.003  # m, a descent stops with the tips this far above the table
POSITION_TOL = 0.001  # m, a free move has arrived when the mount is this close
ANGLE_TOL = 0.02  # rad
SETTLE_TIME = 0.25  # s, longest wait for the servos to settle after a setpoint arrives
FINGER_LEVER = 0.1  # m from a finger's J1 axis to its tip: turns m/s^2 into rad/s^2
PHYSICS_CHECK_EVERY = 40  # substeps between checks for MuJoCo warnings inside a move
JUMP_RETRY = 10  # substeps between tries of a free-air jump while the hand is not yet steady
# A move gives up after the longer of these and TIMEOUT_MARGIN x its travel time at its
# (possibly capped) speed, so a slow guarded move is never cut short by a fixed timeout.
MOUNT_TIMEOUT = 8.0  # s
FINGER_TIMEOUT = 2.0  # s
TIMEOUT_MARGIN = 1.5


class PhysicsError(RuntimeError):
    """The simulation became invalid (MuJoCo warning or non-finite state)."""


def _integrator_hint(model: mujoco.MjModel) -> str:
    """What to try when a world under implicitfast diverges (light objects spinning up)."""
    if model.opt.integrator != mujoco.mjtIntegrator.mjINT_IMPLICITFAST:
        return ""
    return "; with light objects try integrator='implicit' (the 'hard' scenario's)"


@dataclass
class ContactResult:
    """Outcome of a guarded move: which fingers touched, and where the tips were then."""

    contact: np.ndarray  # (3,) bool
    tips: np.ndarray  # (3, 3) tip positions at each finger's first contact (else at the end)
    stopped_on_contact: bool  # a fingertip touch or a guard (force, deflection) stopped the move
    force_stop: bool = False  # a guard (force or deflection), not a fingertip, stopped it
    area: np.ndarray | None = None  # (3,) cm^2, contact-area proxy of the last reading received


_WARNINGS = np.array([
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_CONTACTFULL,
    mujoco.mjtWarning.mjWARN_CNSTRFULL,
], dtype=int)


@dataclass(frozen=True)
class StopRule:
    """How guarded moves stop, built from the world settings (``from_settings``).

    ``force_guard`` (N or None): stop when the estimated vertical load on the mount exceeds it;
    the estimate is the constraint force on the mount's z slide plus Gaussian noise of
    ``force_guard_noise`` N per reading. ``stop_deceleration`` (m/s^2, ``math.inf`` for an
    instant stop) once a stop is known; ``stop_delay`` (s) from a touch to its stop being
    known at worst (the sensing latency, the wait for a frame and any debounce:
    tactofind_envs.world.sensing.stop_delay).
    ``deflection_guard`` (rad or None): a guarded mount move also stops when a finger joint
    reading, as late as a touch, has left its value at the start of the move by more than
    this: a servo box or distal link, which the tips do not sense, is pressing on something.
    """

    force_guard: float | None
    force_guard_noise: float
    stop_deceleration: float
    stop_delay: float
    overtravel_budget: float | None
    deflection_guard: float | None

    @classmethod
    def from_settings(cls, settings) -> StopRule:
        """The stop rule of a world with these WorldSettings."""
        from tactofind_envs.world.sensing import stop_delay

        return cls(settings.force_guard, settings.force_guard_noise, settings.stop_deceleration,
                   stop_delay(settings), settings.overtravel_budget, settings.deflection_guard)

    def capped(self, speed: float, lever: float = 1.0) -> float:
        """The largest guarded speed (m/s, or rad/s for a finger of ``lever`` m) whose stop
        travels at most ``overtravel_budget`` past first contact: v * latency + v^2 / 2a.
        Without a budget, or with an instant stop and no latency, ``speed`` itself."""
        budget, latency, decel = self.overtravel_budget, self.stop_delay, self.stop_deceleration
        if budget is None or (math.isinf(decel) and latency == 0):
            return speed
        if math.isinf(decel):
            v_max = budget / latency
        else:  # v^2 / 2a + v L - budget = 0
            v_max = decel * (-latency + math.sqrt(latency**2 + 2 * budget / decel))
        return min(speed, v_max / lever)


class HandReadout:
    """What the sensing model's camera sees of one hand when it takes a frame."""

    def __init__(self, hand: Hand, data: mujoco.MjData):
        self.hand, self.data = hand, data

    def forces(self) -> np.ndarray:
        return self.data.sensordata[self.hand.touch_slice]

    def area(self) -> np.ndarray:
        return self.hand.contact_area(self.data)

    def tips(self) -> np.ndarray:
        return self.hand.tip_positions(self.data)


class Controller:
    """Runs guarded moves on one model/data pair.

    ``sensing`` is the robot's touch reading (a tactofind_envs.world.sensing.SensingModel,
    advanced after every substep; ``begin()`` at the start of a guarded move, ``known()``
    what it has learnt since); ``stop`` the StopRule; ``on_substep()`` is called after every
    physics substep (video frames); ``free_air`` (tactofind_envs.world.free_air.FreeAir)
    lets mount moves jump across empty air where nothing watches every substep.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        hand: Hand,
        sensing,
        stop: StopRule,
        on_substep: Callable[[], None] | None = None,
        free_air: FreeAir | None = None,
    ):
        self.model, self.data, self.hand = model, data, hand
        self.free_air = free_air  # free-air jumps (fast_forward); None steps every substep
        self.sensing = sensing
        self.stop = stop
        self.on_substep = on_substep
        self._readout = HandReadout(hand, data)
        self.dt = model.opt.timestep
        self._latency_steps = int(round(stop.stop_delay / self.dt))
        self.substeps = 0
        self.jumped_substeps = 0  # of ``substeps``, those advanced by free-air jumps
        self._last_jump_end = -1  # ``substeps`` when the last jump ended
        self._unseen = 0  # substeps run that the sensing model has not yet been advanced by
        self._until_look = 0  # substeps until the sensing model or the physics check is due
        # setpoints start at the actuator targets the env put in data.ctrl
        self.mount_setpoint = self.data.ctrl[self.hand.mount_act].copy()
        self.finger_setpoint = self.data.ctrl[self.hand.finger_act].reshape(-1).copy()

    def _apply(self, mount_velocity: np.ndarray | None = None) -> None:
        ctrl = self.data.ctrl
        if mount_velocity is None:  # no velocity lead: the setpoints as they are
            ctrl[self.hand.mount_act] = self.mount_setpoint
        else:
            lead = self.hand.mount_lead * mount_velocity
            lead[3] = 0.0  # the yaw servo is a plain position actuator with its own kv
            ctrl[self.hand.mount_act] = self.mount_setpoint + lead
        ctrl[self.hand.finger_act.reshape(-1)] = self.finger_setpoint

    def substep(self) -> None:
        mujoco.mj_step(self.model, self.data)
        self.substeps += 1
        self.sensing.advance(1, self._readout)
        if self.substeps % PHYSICS_CHECK_EVERY == 0:  # a blow-up ends a long move early
            self.check_physics()
        if self.on_substep is not None:
            self.on_substep()

    def lazy_substep(self) -> bool:
        """One physics substep, passed to the sensing model only when it is due: at a camera
        frame, at a reading's delivery or at a physics check (SensingModel.substeps_to_event).
        Between those nothing the robot holds can change, so skipping the calls changes no
        result and saves most of the per-substep Python. True when it looked (then
        ``sensing.known()`` may have changed); ``catch_up()`` ends a run of them."""
        mujoco.mj_step(self.model, self.data)
        self._unseen += 1
        if self._unseen < self._until_look:
            return False
        self.catch_up()
        return True

    def catch_up(self) -> None:
        """Advance the sensing model by the substeps lazy_substep ran since it last looked."""
        if self._unseen:
            self.substeps += self._unseen
            self.sensing.advance(self._unseen, self._readout)
            self._unseen = 0
            if self.substeps % PHYSICS_CHECK_EVERY == 0:  # a blow-up ends a long move early
                self.check_physics()
        self._until_look = min(self.sensing.substeps_to_event(),
                               PHYSICS_CHECK_EVERY - self.substeps % PHYSICS_CHECK_EVERY)

    def check_physics(self) -> None:
        counts = self.data.warning.number
        if counts[_WARNINGS].any():
            first = _WARNINGS[np.flatnonzero(counts[_WARNINGS])[0]]
            raise PhysicsError(f"MuJoCo warning {mujoco.mjtWarning(first).name} at "
                               f"t={self.data.time:.3f}s{_integrator_hint(self.model)}")
        # a NaN or inf anywhere makes the sums non-finite (cheaper than two isfinite scans)
        if not np.isfinite(self.data.qpos.sum() + self.data.qvel.sum()):
            raise PhysicsError(f"non-finite state at t={self.data.time:.3f}s"
                               f"{_integrator_hint(self.model)}")

    def step_setpoints(self, delta: np.ndarray, nstep: int) -> None:
        """Joint control: move the 13 setpoints (mount x, y, z, yaw, nine finger joints) by
        ``delta``, clipped to the actuator ranges, and run ``nstep`` substeps (_run_frames)."""
        low, high = self.hand.ctrl_low, self.hand.ctrl_high
        # np.minimum(np.maximum(...)): np.clip's values, without its Python dispatch per call
        self.mount_setpoint = np.minimum(np.maximum(self.mount_setpoint + delta[:4], low[:4]),
                                         high[:4])
        self.finger_setpoint = np.minimum(np.maximum(self.finger_setpoint + delta[4:], low[4:]),
                                          high[4:])
        self._apply()
        self._run_frames(nstep)
        self.check_physics()

    def _run_frames(self, nstep: int) -> None:
        """Run ``nstep`` substeps with the setpoints as they are, in one ``mj_step`` call from
        camera frame to camera frame (the sensing model takes each frame from the state at
        its substep)."""
        remaining = nstep
        while remaining > 0:
            run = min(remaining, self.sensing.substeps_to_frame())
            mujoco.mj_step(self.model, self.data, nstep=run)
            self.sensing.advance(run, self._readout)
            remaining -= run
        self.substeps += nstep

    def hold(self, seconds: float) -> None:
        """Keep all setpoints and let physics run: in mj_step calls from camera frame to
        camera frame (the same substeps as one at a time), or one substep at a time when
        ``on_substep`` watches every substep."""
        self._apply()
        remaining = max(1, round(seconds / self.dt))
        if self.on_substep is not None:
            for _ in range(remaining):
                self.substep()
            remaining = 0
        while remaining > 0:
            until_check = PHYSICS_CHECK_EVERY - self.substeps % PHYSICS_CHECK_EVERY
            run = min(remaining, until_check)
            self._run_frames(run)
            if run == until_check:  # a blow-up ends a long hold early
                self.check_physics()
            remaining -= run
        self.check_physics()

    # -- mount ------------------------------------------------------------------------------
    def _sense(self):
        """(known contact (3,), tip positions logged with that reading or None)."""
        return self.sensing.known()

    def reported_area(self) -> np.ndarray:
        """(3,) cm^2, the contact-area proxy of the latest reading the robot received."""
        return self.sensing.latest.area.copy()

    def _loaded(self) -> bool:
        """The arm's protective stop: the noisy wrist-load estimate exceeds the guard."""
        guard = self.stop.force_guard
        if guard is None:
            return False
        load = abs(self.data.qfrc_constraint[self.hand.dof_adr[2]])
        if self.stop.force_guard_noise > 0:
            load += self.sensing.rng.normal(0.0, self.stop.force_guard_noise)
        return load > guard

    def _deflected(self, start: np.ndarray, readings: deque) -> bool:
        """The deflection guard: a finger joint reading, ``stop_delay`` old, has left its
        value at the start of the move by more than ``deflection_guard`` rad (a link the tips
        do not sense is pressing on something)."""
        readings.append(self.hand.finger_joints(self.data).reshape(-1).copy())
        if len(readings) <= self._latency_steps:
            return False
        return float(np.abs(readings.popleft() - start).max()) > self.stop.deflection_guard

    def move_mount(
        self,
        xyz=None,
        yaw: float | None = None,
        speed: float = MOUNT_SPEED,
        guard: bool = False,
        timeout: float | None = None,
    ) -> ContactResult:
        """Move the mount in a straight line to (x, y, z) [and yaw] at ``speed`` m/s.

        With ``guard`` the move stops when a fingertip contact (or a force or deflection
        guard's stop) becomes known: the setpoint decelerates to rest (StopRule) and the mount
        holds there. The result's tips are the logged tip positions of the contact reading.
        """
        target = self.mount_setpoint.copy()
        if xyz is not None:
            target[:3] = xyz
        if yaw is not None:
            target[3] = yaw
        target = np.clip(target, self.hand.ctrl_low[:4], self.hand.ctrl_high[:4])
        yaw_step = YAW_SPEED * self.dt
        if guard:
            speed = self.stop.capped(speed)
        if timeout is None:
            travel = float(np.linalg.norm(target[:3] - self.mount_setpoint[:3])) / speed
            timeout = max(MOUNT_TIMEOUT, TIMEOUT_MARGIN * travel + SETTLE_TIME)
        tips_at = self.hand.tip_positions(self.data)
        touched = np.zeros(C.NUM_FINGERS, bool)
        settle_steps = 0
        velocity = 0.0  # speed of the setpoint along the line, ramped by MOUNT_ACCEL
        stopping = False
        force_stop = False
        deflection = guard and self.stop.deflection_guard is not None
        if guard:
            self.sensing.begin()
        if deflection:
            joints_start = self.hand.finger_joints(self.data).reshape(-1).copy()
            joint_readings: deque = deque()
        # The loop runs once per physics substep, so it works on Python floats: the same
        # operations in the same order as the vector form (bit-identical setpoints), at a
        # fraction of numpy's per-call cost on 4-vectors. The finger targets do not change
        # during the move: they are written once. The sensing model is looked at only when
        # it is due (lazy_substep), unless a guard or an observer needs every substep.
        self._apply()
        dt, ctrl, mount_act = self.dt, self.data.ctrl, self.hand.mount_act
        lead_gain = self.hand.mount_lead
        t0, t1, t2, t3 = (float(v) for v in target)
        s0, s1, s2, s3 = (float(v) for v in self.mount_setpoint)
        every_substep = (self.on_substep is not None or deflection
                         or (guard and self.stop.force_guard is not None))
        # free-air jumps, unless something watches every substep: an observer, the deflection
        # guard's joint readings, or a force guard's noise draws (a noiseless one reads zero
        # load in free air, so it may jump)
        jumps = (self.free_air is not None and self.on_substep is None and not deflection
                 and (self.stop.force_guard is None or self.stop.force_guard_noise == 0))
        cruise_end = speed * speed / (2 * MOUNT_ACCEL)  # m from the target where braking begins
        retry_at = 0  # substep count from which a free-air jump may be tried
        self.catch_up()
        budget = int(timeout / dt)
        while budget > 0:
            budget -= 1
            d0, d1, d2, d3 = t0 - s0, t1 - s1, t2 - s2, t3 - s3
            dist = math.sqrt(d0 ** 2 + d1 ** 2 + d2 ** 2)
            if stopping:
                velocity = max(0.0, velocity - self.stop.stop_deceleration * dt)
            else:
                velocity = min(speed, velocity + MOUNT_ACCEL * dt, math.sqrt(2 * MOUNT_ACCEL * dist))
            step = velocity * dt
            m0, m1, m2 = d0, d1, d2
            if dist > step:
                scale = step / dist
                m0, m1, m2 = m0 * scale, m1 * scale, m2 * scale
            m3 = 0.0 if stopping else min(max(d3, -yaw_step), yaw_step)
            s0, s1, s2, s3 = s0 + m0, s1 + m1, s2 + m2, s3 + m3
            # the mount's velocity feed-forward (the yaw servo has its own kv: no lead)
            ctrl[mount_act] = (s0 + lead_gain * (m0 / dt), s1 + lead_gain * (m1 / dt),
                               s2 + lead_gain * (m2 / dt), s3)
            jump = 0
            if (jumps and velocity == speed and not stopping and not m3
                    and self.substeps + self._unseen >= retry_at):
                jump, wait = self._free_air_jump_length(
                    (m0, m1, m2), dist - cruise_end - 2 * step, budget + 1)
                retry_at = self.substeps + self._unseen + wait
            if jump:  # this substep and up to jump - 1 more in one closed-form jump
                extra = self._jump((m0, m1, m2), jump, guard) - 1
                budget -= extra
                s0, s1, s2 = s0 + extra * m0, s1 + extra * m1, s2 + extra * m2
                looked = True
            elif every_substep:
                if self.on_substep is not None:  # observers see every substep's setpoint
                    self.mount_setpoint[:] = (s0, s1, s2, s3)
                self.substep()
                looked = True
            else:
                looked = self.lazy_substep()
            if guard and not stopping and looked:
                known, tips = self._sense()
                contact = bool(known[0] or known[1] or known[2])
                loaded = self._loaded() or (deflection
                                            and self._deflected(joints_start, joint_readings))
                if contact or loaded:
                    stopping, touched, force_stop = True, known.copy(), not contact
                    tips_at = self.sensing.noisy_tips(tips if tips is not None
                                                      else self.hand.tip_positions(self.data))
                    if math.isinf(self.stop.stop_deceleration):
                        velocity = 0.0
                        s0, s1, s2, s3 = (float(v) for v in self.hand.mount_position(self.data))
            if stopping and velocity == 0.0:
                self.catch_up()
                self.mount_setpoint[:] = (s0, s1, s2, s3)
                self._apply()
                self.check_physics()
                return ContactResult(touched, tips_at, True, force_stop, self.reported_area())
            if not (m0 or m1 or m2 or m3):
                settle_steps += 1
                err = self.hand.mount_position(self.data) - target
                arrived = np.linalg.norm(err[:3]) < POSITION_TOL and abs(err[3]) < ANGLE_TOL
                if arrived or settle_steps * dt > SETTLE_TIME:
                    break
        self.catch_up()
        self.mount_setpoint[:] = (s0, s1, s2, s3)
        self._apply()
        self.check_physics()
        return ContactResult(touched, self.hand.tip_positions(self.data), False, False,
                             self.reported_area())

    def _free_air_jump_length(self, step: tuple, cruise_left: float,
                              budget: int) -> tuple[int, int]:
        """(substeps a free-air jump may cover now, 0 for none; substeps to wait before the
        next try) for a mount cruising by ``step`` (m per substep). The state must be one a
        real substep left (after a jump, kinematics lag), the hand steady and the scene
        still (tactofind_envs.world.free_air)."""
        if self._unseen == 0 and self._last_jump_end == self.substeps:
            return 0, 1
        step = np.asarray(step)
        if not self.free_air.steady(step / self.dt):
            return 0, JUMP_RETRY
        return self.free_air.jump_length(step, cruise_left, budget)

    def _jump(self, step, substeps: int, guard: bool) -> int:
        """A free-air jump of up to ``substeps`` substeps (FreeAir.jump); returns the substeps
        advanced. The setpoint is the caller's."""
        self.catch_up()
        done = self.free_air.jump(self.sensing, np.asarray(step), substeps, guard)
        self.substeps += done
        self.jumped_substeps += done
        self._last_jump_end = self.substeps
        self.catch_up()
        return done

    def descend(self, speed: float = PROBE_SPEED, floor: float = 0.0) -> ContactResult:
        """Guarded descent: straight down from the mount's setpoint (the line it was sent
        to, not where the servo has it now) until any fingertip touches, or the tips are
        ``TABLE_MARGIN`` above ``floor`` (the table top), whichever comes first."""
        lowest_tip = self.hand.tip_positions(self.data)[:, 2].min() - C.TIP_RADIUS
        z_stop = self.hand.mount_position(self.data)[2] - (lowest_tip - floor - TABLE_MARGIN)
        x, y = self.mount_setpoint[:2]
        return self.move_mount((x, y, z_stop), speed=speed, guard=True)

    # -- fingers ----------------------------------------------------------------------------
    def move_fingers(self, pose, speed: float = FINGER_SPEED, timeout: float = 2.0) -> None:
        """Unguarded move of all finger joints to ``pose`` ((3,) per finger or (3, 3))."""
        target = np.broadcast_to(np.asarray(pose, float), (3, 3)).reshape(-1)
        target = np.clip(target, self.hand.ctrl_low[4:], self.hand.ctrl_high[4:])
        step = speed * self.dt
        # Per substep on Python floats, as move_mount (the same operations as the vector form)
        self._apply()
        ctrl, finger_act = self.data.ctrl, self.hand.finger_act.reshape(-1)
        goal = [float(v) for v in target]
        setpoint = [float(v) for v in self.finger_setpoint]
        self.catch_up()
        for _ in range(int(timeout / self.dt)):
            setpoint = [v + min(max(g - v, -step), step) for v, g in zip(setpoint, goal, strict=True)]
            ctrl[finger_act] = setpoint
            if self.on_substep is not None:  # observers see every substep's setpoint
                self.finger_setpoint[:] = setpoint
                self.substep()
            else:
                self.lazy_substep()
            if setpoint == goal:
                err = np.abs(self.hand.finger_joints(self.data).reshape(-1) - target)
                if err.max() < ANGLE_TOL:
                    break
        self.catch_up()
        self.finger_setpoint[:] = setpoint
        self._apply()
        self.check_physics()

    def close_fingers(
        self, closed_pose, speed: float = TAP_SPEED, timeout: float | None = None
    ) -> ContactResult:
        """Sweep every finger towards ``closed_pose``; each finger stops on its own first
        contact as it becomes known (decelerating at stop_deceleration / FINGER_LEVER) and is
        held there. Ends when every finger touched or reached the closed pose."""
        target = np.broadcast_to(np.asarray(closed_pose, float), (3, 3)).reshape(3, 3)
        target = np.clip(target, self.hand.ctrl_low[4:].reshape(3, 3), self.hand.ctrl_high[4:].reshape(3, 3))
        speed = self.stop.capped(speed, FINGER_LEVER)
        if timeout is None:
            travel = float(np.abs(target.reshape(-1) - self.finger_setpoint).max()) / speed
            timeout = max(FINGER_TIMEOUT, TIMEOUT_MARGIN * travel + SETTLE_TIME)
        alpha = self.stop.stop_deceleration / FINGER_LEVER
        instant = math.isinf(alpha)
        tips_at = self.hand.tip_positions(self.data)
        done_since = None
        self.sensing.begin()
        # Per substep, on Python floats (as move_mount): the same operations in the same order
        # as the vector form. Finger j's joints are entries 3j..3j+2; the mount holds still.
        self._apply()
        dt, ctrl, finger_act = self.dt, self.data.ctrl, self.hand.finger_act.reshape(-1)
        goal = [float(v) for v in target.reshape(-1)]
        setpoint = [float(v) for v in self.finger_setpoint]
        omega = [float(speed)] * C.NUM_FINGERS  # each finger's sweep speed, rad/s
        touched = [False] * C.NUM_FINGERS
        fingers = range(C.NUM_FINGERS)
        # Only the joints whose setpoint is off its goal move (in a tap, the J1s): the others
        # would add 0.0 every substep, so they are left out of the loop and of the ctrl writes.
        moving = [[k for k in range(3 * j, 3 * j + 3) if setpoint[k] != goal[k]] for j in fingers]
        actuator = [int(a) for a in finger_act]
        reached = False  # every untouched finger's setpoint at its goal (stays so once true)
        self.catch_up()
        for i in range(int(timeout / dt)):
            for j in fingers:
                if touched[j] and not instant:
                    omega[j] = max(0.0, omega[j] - alpha * dt)
                if omega[j] > 0:
                    step = omega[j] * dt
                    for k in moving[j]:
                        value = setpoint[k] + min(max(goal[k] - setpoint[k], -step), step)
                        setpoint[k] = ctrl[actuator[k]] = value
            if self.on_substep is not None:  # observers see the setpoint of every substep
                self.finger_setpoint[:] = setpoint
                self.substep()
                looked = True
            else:
                looked = self.lazy_substep()
            if looked:
                known, tips = self._sense()
                now = [bool(known[j]) and not touched[j] for j in fingers]
            if looked and (now[0] or now[1] or now[2]):
                new = np.array(now)
                tips_at[new] = self.sensing.noisy_tips(tips)[new]
                touched = [t or n for t, n in zip(touched, now, strict=True)]
                if instant:
                    joints = self.hand.finger_joints(self.data)
                    for j in np.flatnonzero(new):
                        omega[j] = 0.0
                        setpoint[3 * j:3 * j + 3] = (float(v) for v in joints[j])
                    ctrl[finger_act] = setpoint
            if all(touched) and not any(omega):
                break
            reached = reached or all(setpoint[k] == goal[k] for j in fingers if not touched[j]
                                     for k in moving[j])
            if reached and not any(omega[j] for j in fingers if touched[j]):
                done_since = i if done_since is None else done_since
                if (i - done_since) * dt > 0.1:
                    break
        self.catch_up()
        self.finger_setpoint[:] = setpoint
        touched = np.array(touched)
        self.check_physics()
        untouched = ~touched
        tips_at[untouched] = self.hand.tip_positions(self.data)[untouched]
        return ContactResult(touched, tips_at, bool(touched.any()), False, self.reported_area())
