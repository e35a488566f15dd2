"""GeometricMotion: the kinematic twin's motion, answered by geometry instead of dynamics.

No move calls ``mj_step``: each writes the hand's end state (mount x, y, z, yaw and the nine
finger joints into ``qpos`` and the actuator targets), runs ``mj_kinematics`` and advances
``data.time`` by the move's estimated duration (path length over the controllers' speeds).
Guarded descents are answered by rays (tactofind_envs.world.kinematic_geometry.RayCaster),
closings by swept fingertip capsules (FingerSweep). What this approximates and ignores is
listed in the KinematicWorld docstring (tactofind_envs.world.kinematic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world import scene
from tactofind_envs.world.controllers import (
    FINGER_SPEED,
    MOUNT_SPEED,
    PROBE_SPEED,
    TABLE_MARGIN,
    TAP_SPEED,
    YAW_SPEED,
    ContactResult,
)
from tactofind_envs.world.kinematic_geometry import RAY_GROUP, FingerSweep, HandFrames, RayCaster
from tactofind_envs.world.motion import Motion

# m the hand travels after another part's contact before the guard trips (the load builds up);
# 2 mm: occupancy agreement under "ideal" 98.6 -> 98.9 % on dev seeds 6000..6007
GUARD_SLACK = 0.002
CONTACT_TOL = 0.001  # m: tips this close to the first one's contact touch in the same stop
# m: a guarded descent that starts with the lowest tip this close to SAFE_TIP_HEIGHT (or
# higher) starts clear of everything: it meets the first surface with the guards armed
CLEAR_TOL = 0.001
# cm^2: contact-area reading of a touching tip (no penetration to derive it from); physics
# reads 0.05-0.5 cm^2 at a guarded stop (hand.contact_area at 0.1-0.7 mm of penetration)
NOMINAL_CONTACT_AREA = 0.2


@dataclass
class SweptContact:
    """What the last closing touched (ground truth, for the twin's lift judge)."""

    contact: np.ndarray  # (3,) bool
    objects: np.ndarray  # (3,) index of the object each tip touched, -1 none
    normals: np.ndarray  # (3, 3) the object's outward surface normal at each contact


def _as_slice(indices: np.ndarray):
    """A slice when ``indices`` are consecutive (faster to write), else the indices."""
    indices = np.asarray(indices)
    if np.array_equal(indices, indices[0] + np.arange(len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


class GeometricMotion(Motion):
    """Moves by writing end states; stops where rays and swept capsules first meet a surface."""

    drop_clearance = 0.0  # poses are written at rest: nothing drops

    def __init__(self, settings):
        #: a hand part other than a tip stops a guarded descent from clear of everything:
        #: the arm's force guard or the fingers' deflection guard is on
        self.parts_guard = settings.force_guard is not None or settings.deflection_guard is not None
        self.frames: HandFrames | None = None  # the hand is the same in every scene
        self._sweep_tables: dict = {}  # FingerSweep's tables, kept across scenes
        self._prepared: mujoco.MjModel | None = None
        self.last_close: SweptContact | None = None

    def bind(self, bin_scene, on_substep=None) -> None:
        self.bin_scene = bin_scene
        self.on_substep = on_substep
        bin_scene.set_island_sleep(False)  # no mj_step from here on: mj_kinematics moves all
        # the settle's last mj_step left body positions one substep behind qpos; the twin only
        # moves them by mj_kinematics, so bring them up to date before the episode starts
        mujoco.mj_kinematics(bin_scene.model, bin_scene.data)
        if self._prepared is not bin_scene.model:
            self._prepare(bin_scene)
        self._pose = np.asarray(C.PROBE_FINGER_POSE, float)  # the reset's home pose
        self._touching = np.zeros(C.NUM_FINGERS, bool)
        self.last_close = None

    def _prepare(self, bin_scene) -> None:
        """Ray and sweep structures for a newly compiled scene."""
        model, data, hand = bin_scene.model, bin_scene.data, bin_scene.hand
        geoms = np.concatenate([o.geoms for o in bin_scene.compiled.objects]).astype(int)
        # rays see only the objects' collision geoms: they go to a group of their own (hidden
        # in renders, as group 3 is) and need a visible alpha (mj_ray skips alpha-0 geoms)
        model.geom_group[geoms] = RAY_GROUP
        model.geom_rgba[geoms, 3] = np.where(model.geom_rgba[geoms, 3] == 0, 1.0,
                                             model.geom_rgba[geoms, 3])
        self._geom_object = np.full(model.ngeom, -1)
        for k, obj in enumerate(bin_scene.compiled.objects):
            self._geom_object[obj.geoms] = k
        walls = [model.geom(n).id for n in C.BIN_WALL_GEOMS]
        if self.frames is None:
            self.frames = HandFrames(model, hand)
        self.rays = RayCaster(model, data, walls, geoms)
        self.sweeper = FingerSweep(model, data, hand, self.frames, geoms, self._sweep_tables)
        self._model, self._data, self._hand = model, data, hand
        self._qpos = _as_slice(hand.qpos_adr)  # the robot's 13 joints, actuators, dofs
        self._qvel = _as_slice(hand.dof_adr)
        self._ctrl = _as_slice(hand.actuators)
        self._tips = _as_slice(hand.tip_sites)
        self._mount_low = hand.ctrl_low[:4].copy()
        self._mount_high = hand.ctrl_high[:4].copy()
        self._prepared = model

    # -- the robot's state --------------------------------------------------------------------
    def mount_position(self) -> np.ndarray:
        return self._data.qpos[self._qpos][:4].copy()

    @property
    def mount_setpoint(self) -> np.ndarray:
        return self.mount_position()  # the hand is always where it was sent

    def tip_positions(self) -> np.ndarray:
        return self._hand.tip_positions(self._data)

    def contact_area(self) -> np.ndarray:
        return np.where(self._touching, NOMINAL_CONTACT_AREA, 0.0)

    def _fingers(self) -> np.ndarray:
        return self._data.qpos[self._qpos][4:].copy()

    def set_hand(self, mount, fingers, seconds: float = 0.0) -> None:
        """Write the hand's pose (mount clipped to its range; fingers (3,) per finger or
        (3, 3)), run forward kinematics and advance the clock by ``seconds``."""
        # np.clip's values, without its wrapper's cost
        mount = np.minimum(np.maximum(np.asarray(mount, float), self._mount_low), self._mount_high)
        fingers = np.asarray(fingers, float)
        self._write_hand(mount, np.tile(fingers, 3) if fingers.ndim == 1 else fingers.reshape(-1),
                         seconds)

    def _write_hand(self, mount: np.ndarray, fingers: np.ndarray, seconds: float) -> None:
        """``set_hand`` for a mount pose within its range and (9,) finger joints."""
        data = self._data
        joints = np.concatenate((mount, fingers))  # ROBOT_JOINTS order
        data.qpos[self._qpos] = joints
        data.qvel[self._qvel] = 0.0
        data.ctrl[self._ctrl] = joints
        data.time += seconds
        mujoco.mj_kinematics(self._model, data)
        if self.on_substep is not None:
            self.on_substep()

    def _travel(self, start, end, speed: float = MOUNT_SPEED) -> float:
        """Seconds of a straight mount move (and yaw turn) from ``start`` to ``end``."""
        step = end[:3] - start[:3]
        # np.linalg.norm of a vector is exactly this: sqrt(x . x)
        return max(math.sqrt(step.dot(step)) / speed, abs(end[3] - start[3]) / YAW_SPEED)

    def _lowest_tip(self) -> float:
        return float(self._data.site_xpos[self._tips, 2].min() - C.TIP_RADIUS)

    def _open_pose(self) -> np.ndarray:
        if self._pose is None:
            raise RuntimeError("a guarded move needs the fingers in one pose for all three "
                               "(open them first)")
        return self._pose

    # -- moves ------------------------------------------------------------------------------
    def _guarded_stop(self, frames: dict, travel: float, parts: bool):
        """A guarded straight-down move of at most ``travel`` m for the hand in ``frames``:
        (distance moved, tips touching (3,), guard stop). With ``parts`` a hand part other
        than a tip meeting a surface first stops the move (GUARD_SLACK after it: a tip
        touching within that of the part's contact still wins); otherwise such parts are
        ignored (in physics they push the object aside)."""
        drop = self.rays.descent(frames, include_parts=parts)
        tips_first = float(drop[:C.NUM_FINGERS].min())
        first = min(tips_first, float(drop[C.NUM_FINGERS]) + GUARD_SLACK)
        if first >= travel:
            return travel, np.zeros(C.NUM_FINGERS, bool), False
        first = max(first, 0.0)
        contact = drop[:C.NUM_FINGERS] <= first + CONTACT_TOL
        return first, contact, bool(not contact.any())

    def _drop(self, start: np.ndarray, xy_yaw: np.ndarray, bottom: float, parts: bool,
              speed: float) -> ContactResult:
        """A guarded vertical descent over (x, y, yaw) ``xy_yaw`` from ``start``'s height down
        to mount height ``bottom`` at most; the hand ends where it stopped."""
        top = np.array([xy_yaw[0], xy_yaw[1], start[2], xy_yaw[2]])
        frames = self.frames.world(self._open_pose(), top,
                                   ("tips", "points" if parts else "tip_points"))
        travel = float(start[2] - bottom)
        moved, contact, force_stop = self._guarded_stop(frames, travel, parts)
        end = top.copy()
        end[2] = bottom if moved >= travel else start[2] - moved
        self._write_hand(end, self._fingers(), self._travel(start, end, speed))
        self._touching = contact
        return ContactResult(contact, frames["tips"] - np.array([0.0, 0.0, moved]),
                             bool(force_stop or contact.any()), force_stop,
                             self.contact_area())

    def move_mount(self, xyz=None, yaw: float | None = None, speed: float = MOUNT_SPEED,
                   guard: bool = False) -> ContactResult:
        """A guarded move that goes down is checked as a vertical descent at its end point's
        x, y (a move that also goes sideways is checked there only); a descent that starts
        clear of everything stops at hand parts too when a guard is on (``parts_guard``:
        the first descent onto an object meets it with the guard armed; later ones from
        beside it pass, as in physics the pressed object gives way)."""
        start = self.mount_position()
        target = start.copy()
        if xyz is not None:
            target[:3] = xyz
        if yaw is not None:
            target[3] = yaw
        target = np.minimum(np.maximum(target, self._mount_low), self._mount_high)
        if guard and target[2] < start[2]:
            clear = self._lowest_tip() >= C.SAFE_TIP_HEIGHT - CLEAR_TOL
            return self._drop(start, target[[0, 1, 3]], target[2],
                              self.parts_guard and clear, speed)
        self._write_hand(target, self._fingers(), self._travel(start, target, speed))
        return ContactResult(np.zeros(C.NUM_FINGERS, bool), self.tip_positions(), False)

    def descend(self, speed: float = PROBE_SPEED) -> ContactResult:
        """Down until a tip touches or the tips are TABLE_MARGIN above the table; a probe
        always starts clear of the objects, so hand parts stop it under a guard."""
        start = self.mount_position()
        bottom = start[2] - (self._lowest_tip() - TABLE_MARGIN)
        return self._drop(start, start[[0, 1, 3]], bottom, self.parts_guard, speed)

    def move_fingers(self, pose, speed: float = FINGER_SPEED) -> None:
        target = np.asarray(pose, float)
        now = self._fingers()
        seconds = float(np.abs(now.reshape(3, 3) - target).max()) / speed
        fingers = np.tile(target, 3) if target.ndim == 1 else target.reshape(-1)
        self._write_hand(self.mount_position(), fingers, seconds)
        self._pose = target if target.ndim == 1 else None
        self._touching = np.zeros(C.NUM_FINGERS, bool)

    def close_fingers(self, closed_pose, speed: float = TAP_SPEED) -> ContactResult:
        """Every finger's J1 swept from the open pose towards ``closed_pose``'s J1 (J0, J2
        kept); each stops at its own first contact (0.1 mm), where its tip is reported."""
        pose = self._open_pose()
        span = float(np.asarray(closed_pose, float)[1] - pose[1])
        mount = self.mount_position()
        swept, geoms, tips, normals = self.sweeper.sweep(pose, mount, span, normals=True)
        contact = geoms >= 0
        fingers = np.tile(pose, (3, 1))
        fingers[:, 1] = pose[1] + swept
        self._write_hand(mount, fingers.reshape(-1), float(swept.max()) / speed)
        self._pose = None
        self._touching = contact
        self.last_close = SweptContact(contact, np.where(contact, self._geom_object[geoms], -1),
                                       normals)
        return ContactResult(contact, tips, bool(contact.any()), False, self.contact_area())

    def tighten(self, j1_step: float) -> None:
        """Nothing moves: the rigid object stops the fingers where they touched."""

    def hold(self, seconds: float) -> None:
        self._data.time += seconds

    def joint_step(self, action: np.ndarray) -> np.ndarray:
        raise RuntimeError(
            "KinematicWorld answers primitive macro actions only; joint control needs "
            "fidelity='physics'"
        )

    # -- the objects ------------------------------------------------------------------------
    def place_objects(self, placements) -> None:
        """Write these object poses exactly (no drop, no settling)."""
        scene.apply_placements(self.bin_scene.compiled, self._data, placements)
        mujoco.mj_kinematics(self._model, self._data)

    def restore_objects(self) -> None:
        """Write back the settled poses of this episode's reset."""
        data, settled = self._data, self.bin_scene.settled_qpos
        for obj in self.bin_scene.compiled.objects:
            if obj.qpos >= 0:
                data.qpos[obj.qpos:obj.qpos + 7] = settled[obj.qpos:obj.qpos + 7]
                data.qvel[obj.dof:obj.dof + 6] = 0.0
        if self.bin_scene.compiled.static:
            scene.apply_placements(self.bin_scene.compiled, data, self.bin_scene.placements)
        mujoco.mj_kinematics(self._model, data)
