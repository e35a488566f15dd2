"""Free-air fast-forward: a hand cruising through empty air advances in one jump.

Most substeps of a probe simulate the hand gliding down or up through empty air at a constant
speed. Once the servo transients have died out, that motion is a pure translation: the mount
joints advance by the setpoint's increment every substep, every other hand joint stays where
it is, and nothing else moves (every object asleep, or welded in place). So the state after n
substeps is known in closed form, and the controller (tactofind_envs.world.controllers) jumps
there instead of stepping, while:

- the hand is **steady**: every hand joint's velocity is within STEADY_VELOCITY_TOL of its
  steady value (the setpoint's velocity on the moving mount axes, zero elsewhere) and its
  acceleration within STEADY_ACCEL_TOL; the yaw does not turn;
- the **rest of the scene is still**: every object's kinematic tree is asleep (MuJoCo island
  sleeping), or, with sleeping off, every object velocity is within STEADY_VELOCITY_TOL;
- the hand stays **clear**: the jump is no longer than the smallest distance between a hand
  collision geom and any geom it can collide with (MuJoCo's ``mj_geomDistance``), less MARGIN
  and one substep's travel. A translation by d shortens no distance by more than d, so no
  contact can begin inside the jump, and stepping resumes MARGIN before the nearest surface.

The jump advances the clock, the setpoint ramp and the mount joints as stepping would, and
feeds the sensing model every camera frame it would have taken (zero force, zero area, the tip
positions of that substep), so its misses and false contacts are drawn as before, and a false
contact that arrives mid-jump stops a guarded move at the same substep. What it does not
reproduce is floating-point rounding and the last of the servo transients within the
tolerances below: the jumped state agrees with the stepped one to a few 1e-11 m.
``fast_forward=False`` (a world setting) steps every substep: the reference.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from tactofind_envs import constants as C

# A hand joint's velocity off its steady value (m/s or rad/s) and its acceleration (m/s^2 or
# rad/s^2): at these, jumped and stepped probes agree on the tips at contact to 4e-11 m.
STEADY_VELOCITY_TOL = 1e-7
STEADY_ACCEL_TOL = 1e-5
MARGIN = 0.002  # m, a jump ends this far before the nearest surface the hand could touch
MIN_JUMP = 8  # substeps: a shorter jump saves less than the clearance query costs
_ZEROS = np.zeros(C.NUM_FINGERS)


class JumpReadout:
    """What the sensing model's camera sees during a jump: no touch, and the tips where the
    steady translation puts them (a frame after substep c reads the state of substep c - 1,
    as after ``mj_step``)."""

    untouched = True  # no force on any tip: a noiseless, infallible sensor has nothing to draw

    def __init__(self, tips: np.ndarray, step: np.ndarray, clock: int):
        self._tips, self._step, self._clock = tips, step, clock
        self.now = clock  # the sensing model's clock when the next frame is taken

    def forces(self) -> np.ndarray:
        return _ZEROS

    def area(self) -> np.ndarray:
        return _ZEROS.copy()

    def tips(self) -> np.ndarray:
        return self._tips + (self.now - self._clock) * self._step


class FreeAir:
    """The checks and the clearance query of free-air jumps for one compiled scene."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, hand):
        self.model, self.data, self.hand = model, data, hand
        tree = int(model.dof_treeid[hand.dof_adr[0]])
        self.other_trees = np.array([t for t in range(model.ntree) if t != tree], int)
        self.other_dofs = np.flatnonzero(model.dof_treeid != tree)
        in_hand = model.body_treeid[model.geom_bodyid] == tree
        collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        hand_geoms = np.flatnonzero(in_hand & collides)
        others = np.flatnonzero(~in_hand & collides)
        ct, ca, body = model.geom_contype, model.geom_conaffinity, model.geom_bodyid
        excluded = {int(s) for s in model.exclude_signature}  # body pairs never collided
        pairs = [(h, o) for h in hand_geoms for o in others
                 if ((ct[h] & ca[o]) or (ct[o] & ca[h]))
                 and (int(body[h]) << 16) + int(body[o]) not in excluded
                 and (int(body[o]) << 16) + int(body[h]) not in excluded]
        self.pairs = np.array(pairs, int).reshape(-1, 2)
        self._plane = model.geom_type[self.pairs[:, 1]] == mujoco.mjtGeom.mjGEOM_PLANE
        self._rbound = model.geom_rbound[self.pairs].sum(axis=1)
        self._expected = np.zeros(len(hand.dof_adr))
        self._fromto = np.zeros(6)

    def steady(self, mount_velocity: tuple[float, float, float]) -> bool:
        """The hand translates at ``mount_velocity`` (m/s) with every transient gone, and the
        rest of the scene is still."""
        data, dofs = self.data, self.hand.dof_adr
        self._expected[:3] = mount_velocity
        if np.abs(data.qvel[dofs] - self._expected).max() > STEADY_VELOCITY_TOL:
            return False
        if np.abs(data.qacc[dofs]).max() > STEADY_ACCEL_TOL:
            return False
        if self.model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP:
            return not data.tree_awake[self.other_trees].any()
        return not len(self.other_dofs) or (
            np.abs(data.qvel[self.other_dofs]).max() <= STEADY_VELOCITY_TOL)

    def clearance(self, direction: np.ndarray, reach: float) -> float:
        """How far (m, at most ``reach``) the hand may translate along the unit vector
        ``direction`` and stay MARGIN away from everything it can touch.

        Each pair of collision geoms is convex, so their distance is a convex function of
        the translation and never falls below its tangent: from distance d with unit normal n
        (hand to other), a move of L along u leaves at least d - (u . n) L. A pair the hand
        moves along or away from (u . n <= 0) never comes closer.
        """
        model, data, fromto = self.model, self.data, self._fromto
        xpos = data.geom_xpos
        look = reach + MARGIN
        centers = np.linalg.norm(xpos[self.pairs[:, 0]] - xpos[self.pairs[:, 1]], axis=1)
        free = reach
        for h, o in self.pairs[self._plane | (centers - self._rbound < look)]:
            dist = mujoco.mj_geomDistance(model, data, int(h), int(o), look, fromto)
            if dist >= look:
                continue
            if dist <= MARGIN:
                return 0.0
            approach = float(direction @ (fromto[3:] - fromto[:3])) / dist
            if approach > 0.0:
                free = min(free, (dist - MARGIN) / approach)
        return free

    def jump_length(self, step: np.ndarray, cruise_left: float, budget: int) -> tuple[int, int]:
        """(substeps a jump may cover, 0 for none worth it; substeps to wait before asking
        again): the hand translates by ``step`` (m, (3,)) per substep, may cruise
        ``cruise_left`` m more before its setpoint ramp slows, and has ``budget`` substeps of
        the move left."""
        travel = float(np.linalg.norm(step))  # m per substep
        room = min(cruise_left, budget * travel)
        if travel <= 0.0 or room < MIN_JUMP * travel:
            return 0, budget  # not again in this move: the cruise will not get longer
        # the geoms' poses lag the state by one substep (as after mj_step)
        free = self.clearance(step / travel, room + travel) - travel
        n = math.floor(min(free, room) / travel)
        if n >= MIN_JUMP:
            return n, 0
        # a distance shrinks by at most the travel: no jump before the hand has moved this far
        return 0, max(1, math.ceil((MIN_JUMP * travel - free) / travel))

    def jump(self, sensing, step: np.ndarray, substeps: int, stop_on_contact: bool) -> int:
        """Advance the steady translation by ``step`` (m per substep) ``substeps`` substeps in
        closed form, feeding ``sensing`` every frame it would have taken; with
        ``stop_on_contact`` (a guarded move) the jump ends at the delivery of a reading that
        reports contact. Returns the substeps advanced; data's positions are left as after
        ``mj_step`` (those of the state one substep before the last)."""
        data, qpos = self.data, self.hand.mount_qpos
        readout = JumpReadout(self.hand.tip_positions(data), step, sensing.clock)
        remaining = substeps
        while remaining > 0:
            chunk = min(remaining, sensing.substeps_to_event())
            readout.now = sensing.clock + chunk
            sensing.advance(chunk, readout)
            remaining -= chunk
            if stop_on_contact and sensing.known()[0].any():
                break
        done = substeps - remaining
        for axis in range(3):
            data.qpos[qpos[axis]] += (done - 1) * step[axis]
        mujoco.mj_kinematics(self.model, data)
        for axis in range(3):
            data.qpos[qpos[axis]] += step[axis]
        data.time += done * self.model.opt.timestep
        return done
