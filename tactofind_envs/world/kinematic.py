"""KinematicWorld: the kinematic twin of PhysicsWorld, for fast training (``fidelity="kinematic"``).

Same scenes, same macro actions, same results; no dynamics in any macro action. See the class
docstring for exactly what it models and what it ignores; ``benchmarks/twin.py`` measures how
well it agrees with physics (``benchmarks/results/twin.md``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs import scene
from tactofind_envs.controllers import (
    FINGER_SPEED,
    MOUNT_SPEED,
    PROBE_SPEED,
    TABLE_MARGIN,
    TAP_SPEED,
    YAW_SPEED,
)
from tactofind_envs.grasping import HOLD_SECONDS, LIFT_HEIGHT, LIFT_SPEED, RECENTRE_TRIES
from tactofind_envs.tapping import (
    APPROACH_SPEED,
    BLOCKED_RETRIES,
    BLOCKED_SHIFT,
    CLOSED_J1,
    level_mount_z,
    wall_safe_yaw,
)
from tactofind_envs.world.base import GraspResult, ProbeResult, TapResult
from tactofind_envs.world.kinematic_geometry import RAY_GROUP, FingerSweep, HandFrames, RayCaster
from tactofind_envs.world.physics import PARK_DY, PARK_X, PARK_Y0, PhysicsWorld
from tactofind_envs.world.settings import tip_object_friction

# m the hand travels after another part's contact before the guard trips (the load builds up);
# 2 mm: occupancy agreement under "ideal" 98.6 -> 98.9 % on dev seeds 6000..6007
GUARD_SLACK = 0.002
CONTACT_TOL = 0.001  # m: tips this close to the first one's contact touch in the same stop
# cm^2: contact-area reading of a touching tip (no penetration to derive it from); physics
# reads 0.05-0.5 cm^2 at a guarded stop (hand.contact_area at 0.1-0.7 mm of penetration)
NOMINAL_CONTACT_AREA = 0.2
# A caging grasp lifts when no tip sits on a surface tilted upwards by more than friction
# allows, less this margin (the squeeze of a position-servoed finger is weak): fitted on 84
# grasps against physics (seeds 3000..3013, both scenarios; benchmarks/results/twin.md
# measures it on the evaluation seeds): vertical and overhanging contacts hold at mu 0.5,
# up to ~17 deg of upward tilt at mu 1.0.
GRASP_TILT_OFFSET = 0.4
OPEN = np.array(C.OPEN_FINGER_POSE, float)
PROBE = np.array(C.PROBE_FINGER_POSE, float)
_PROBE_FINGERS = np.tile(PROBE, 3)  # the nine finger joints of a probe


def _as_slice(indices: np.ndarray):
    """A slice when ``indices`` are consecutive (faster to write), else the indices."""
    indices = np.asarray(indices)
    if np.array_equal(indices, indices[0] + np.arange(len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


class KinematicWorld(PhysicsWorld):
    """The kinematic twin: PhysicsWorld's scenes, answered by geometry instead of dynamics.

    Shared with PhysicsWorld (inherited): the object draw, placements, per-episode friction
    and mass, the 0.3 s physics settle at reset (so a seed gives the same settled scene in
    both fidelities, island sleeping included), ground truth, and the robot readings (``robot_observation``,
    ``tip_positions``, with the sensing model's tip-position noise where set). The macro
    actions never call ``mj_step``: they write the hand's end state (mount x, y, z, yaw and
    the nine finger joints into ``qpos`` and the actuator targets) and run ``mj_kinematics``.

    How each macro action is approximated:

    - **probe(xy)**: the hand in PROBE_FINGER_POSE, yaw 0, at the physics probe's safe
      height. Each fingertip capsule is sampled as CAPSULE_SPHERES spheres along its axis,
      13 near-vertical rays under each (center, rings at 0.55 and 0.9 tip radius): 156 rays,
      one ``mj_multiRay`` call against the objects' collision geoms (table and bin walls
      from their model boxes). A ray gives the height at which that bit of tip surface
      would touch; the hand descends until the first tip touches, or until the tips are
      TABLE_MARGIN above the table. Contact: tips within CONTACT_TOL (1 mm) of the first
      touch; tips are reported at that stop and the hand ends lifted back, as in physics.
      With a force guard (``settings.force_guard`` set, the ideal scenario's 2 N) or a
      deflection guard (``settings.deflection_guard``) the rest of the hand (servo boxes,
      distal links, palm; sample points of their lower halves in the same ray call) stops
      the descent too when it meets a surface first (GUARD_SLACK, 2 mm, after it: the load
      builds up): a force stop with no tip contact. Without a guard those parts are ignored.
    - **tap(center, level)**: the approach of Tapper.go_to (lift clear, wall-safe yaw,
      descent to the level with open fingers; an open tip landing on an object blocks it:
      the same 1 cm lift, BLOCKED_SHIFT re-centering and retries), the descent answered by
      the same rays. With either guard, the first descent onto a center (coming from a
      lift) also stops where another hand part meets a surface (a force stop: the tap
      happens at that height, as in physics); later descents at the same center check the
      tips only (in physics the object, pressed by a servo, has given way by then; without
      a guard it is always pushed aside, and the twin lets the hand pass). The closing sweeps
      each finger's J1 from the open pose towards CLOSED_J1 as a rigid rotation about its
      J1 axis (forward kinematics, tabled every SWEEP_STEP = 1 mrad), with conservative
      advancement on ``mj_geomDistance`` between the tip capsule and the object geoms near
      its path; each finger stops at its own first contact (0.1 mm), its tip position there
      is reported, and the fingers end open.
    - **grasp(center, level)**: the same approach and closing, with the physics grasp's
      re-centering on the contact centroid (RECENTRE_TRIES). Rule: *caged* when all three
      tips touch one object; *lifted* when caged and no contact's surface faces upwards
      more than friction allows: the z component of the object's outward normal at every
      contact (``mj_geomDistance``'s nearest-point segment) at most sin(atan(mu)) - 0.4
      (``grasp_tilt_limit``; mu the tip-object friction). A cone gripped low slips out, a
      cylinder's side or an overhang holds. The object is not moved; the hand ends
      LIFT_HEIGHT up with the fingers where they touched.
    - **present_alone / restore_placements**: the poses are written exactly (resting height,
      no drop, no settle); restore writes back the settled poses of reset.
    - **hover, lift_clear**: the end pose of the physics move, written directly.
    - ``data.time`` advances by an estimate of each action's duration (path lengths over the
      controllers' speeds), so ``reward_time`` and ``sim_time`` stay meaningful.

    What it ignores: object motion of every kind (objects never move, tip, slide or fall;
    displacement 0, nothing tipped), so the paper's problem (touch moves objects) is absent;
    the hand's parts other than the tips, except as a force-guard stop in a probe; contact
    latency, stop deceleration and overtravel (stops are geometric, at first contact); the
    force guard's noise and the deflection guard's threshold (either stops where a part
    meets a surface, GUARD_SLACK later); contact misses, false contacts and touch-force noise
    (``sensor_noise``, ``contact_miss_rate``, ``false_contact_rate``, so ``contact_debounce``
    changes nothing; the inherited robot readings keep ``tip_position_noise``); friction,
    mass, squeeze force (``grasp_squeeze``) and contact area (areas read NOMINAL_CONTACT_AREA
    on touching tips, 0 elsewhere); collisions during unguarded moves (lateral moves, lifts,
    finger opening pass through objects); a guarded approach that also moves sideways is
    checked at its end point only.
    ``joint_step`` raises: the twin serves primitive control only.
    """

    # -- scene --------------------------------------------------------------------------------
    def _load_scene(self, assets: tuple) -> None:
        super()._load_scene(assets)
        if getattr(self, "_prepared_model", None) is self.model:
            return
        model = self.model
        geoms = np.concatenate([o.geoms for o in self.scene.objects]).astype(int)
        # rays see only the objects' collision geoms: they go to a group of their own (hidden
        # in renders, as group 3 is) and need a visible alpha (mj_ray skips alpha-0 geoms)
        model.geom_group[geoms] = RAY_GROUP
        model.geom_rgba[geoms, 3] = np.where(model.geom_rgba[geoms, 3] == 0, 1.0,
                                             model.geom_rgba[geoms, 3])
        self._geom_object = np.full(model.ngeom, -1)
        for k, obj in enumerate(self.scene.objects):
            self._geom_object[obj.geoms] = k
        walls = [model.geom(n).id for n in C.BIN_WALL_GEOMS]
        # the hand is the same in every scene: keep its cached frames and sweep tables
        if getattr(self, "frames", None) is None:
            self.frames = HandFrames(model, self.hand)
        tables = self.sweeper._tables if getattr(self, "sweeper", None) is not None else None
        self.rays = RayCaster(model, self.data, walls, geoms)
        self.sweeper = FingerSweep(model, self.data, self.hand, self.frames, geoms, tables)
        self._qpos = _as_slice(self.hand.qpos_adr)  # the robot's 13 joints, actuators, dofs
        self._qvel = _as_slice(self.hand.dof_adr)
        self._ctrl = _as_slice(self.hand.actuators)
        self._tips = _as_slice(self.hand.tip_sites)
        self._mount_low = self.hand.ctrl_low[:4].copy()
        self._mount_high = self.hand.ctrl_high[:4].copy()
        self._prepared_model = model

    def reset(self, rng: np.random.Generator, options: dict | None = None) -> None:
        super().reset(rng, options)  # the physics world's settle, island sleeping included
        self.set_island_sleep(False)  # no mj_step from here on: mj_kinematics moves every body
        self._settled_qpos = self.data.qpos.copy()
        self._level: int | None = None

    def place(self, placements, settle: float = 0.0) -> None:
        """Write these object poses exactly (no drop, no settling)."""
        scene.apply_placements(self.scene, self.data, placements)
        mujoco.mj_kinematics(self.model, self.data)

    def present_alone(self, index: int) -> None:
        presentation = []
        for k, asset in enumerate(self.objects):
            pose = asset.stable_poses[0]
            xy = (0.0, 0.0) if k == index else (PARK_X, PARK_Y0 + PARK_DY * k)
            quat = scene.quat_mul(scene.yaw_quat(0.0), pose.quat)
            presentation.append(scene.Placement(np.array([xy[0], xy[1], pose.z]), quat,
                                                pose.radius_xy, pose.height))
        self.place(presentation)

    def restore_placements(self) -> None:
        for obj in self.scene.objects:
            if obj.qpos >= 0:
                self.data.qpos[obj.qpos:obj.qpos + 7] = self._settled_qpos[obj.qpos:obj.qpos + 7]
                self.data.qvel[obj.dof:obj.dof + 6] = 0.0
        if self.scene.static:
            scene.apply_placements(self.scene, self.data, self.placements)
        mujoco.mj_kinematics(self.model, self.data)

    # -- the robot's state --------------------------------------------------------------------
    def _mount(self) -> np.ndarray:
        return self.data.qpos[self._qpos][:4].copy()

    def _set_hand(self, mount, fingers, seconds: float = 0.0) -> None:
        """Write the hand's pose (qpos and actuator targets), run forward kinematics and
        advance the clock by ``seconds`` of estimated motion."""
        # np.clip's values, without its wrapper's cost
        mount = np.minimum(np.maximum(np.asarray(mount, float), self._mount_low), self._mount_high)
        fingers = np.asarray(fingers, float)
        self._write_hand(mount, np.tile(fingers, 3) if fingers.ndim == 1 else fingers.reshape(-1),
                         seconds)

    def _write_hand(self, mount: np.ndarray, fingers: np.ndarray, seconds: float) -> None:
        """``_set_hand`` for a mount pose within its range and (9,) finger joints."""
        data = self.data
        joints = np.concatenate((mount, fingers))  # ROBOT_JOINTS order
        data.qpos[self._qpos] = joints
        data.qvel[self._qvel] = 0.0
        data.ctrl[self._ctrl] = joints
        controller = getattr(self, "controller", None)
        if controller is not None:  # keep the setpoints in step (physics code may run next)
            controller.mount_setpoint = joints[:4].copy()
            controller.finger_setpoint = joints[4:].copy()
        data.time += seconds
        mujoco.mj_kinematics(self.model, data)
        if self.substep_callback is not None:
            self.substep_callback()

    def _travel(self, start, end, speed: float = MOUNT_SPEED) -> float:
        """Seconds of a straight mount move (and yaw turn) from ``start`` to ``end``."""
        start, end = np.asarray(start, float), np.asarray(end, float)
        step = end[:3] - start[:3]
        # np.linalg.norm of a vector is exactly this: sqrt(x . x)
        return max(math.sqrt(step.dot(step)) / speed, abs(end[3] - start[3]) / YAW_SPEED)

    def _finger_time(self, fingers) -> float:
        now = self.data.qpos[self._qpos][4:]
        if fingers is PROBE and now.tobytes() == _PROBE_FINGERS.tobytes():
            return 0.0  # already in the probe pose (what the difference below gives)
        return float(np.abs(now.reshape(3, 3) - fingers).max()) / FINGER_SPEED

    def _lowest_tip(self) -> float:
        return float(self.data.site_xpos[self._tips, 2].min() - C.TIP_RADIUS)

    # -- macro actions ------------------------------------------------------------------------
    def _guarded_stop(self, frames: dict, travel: float, parts: bool = True):
        """A guarded straight-down move of at most ``travel`` m for the hand in ``frames``:
        (distance moved, tips touching (3,), guard stop). With a force guard
        (``settings.force_guard``, the ideal world's 2 N) or a deflection guard
        (``settings.deflection_guard``) and ``parts``, a hand part other
        than a tip meeting a surface first stops the move; otherwise such parts are ignored
        (in physics they push the object aside)."""
        guard = parts and self._parts_guard
        drop = self.rays.descent(frames, include_parts=guard)
        tips_first = float(drop[:C.NUM_FINGERS].min())
        # the guard trips once the load has built up: a tip touching within GUARD_SLACK of
        # the part's contact still wins
        first = min(tips_first, float(drop[C.NUM_FINGERS]) + GUARD_SLACK)
        if first >= travel:
            return travel, np.zeros(C.NUM_FINGERS, bool), False
        first = max(first, 0.0)
        contact = drop[:C.NUM_FINGERS] <= first + CONTACT_TOL
        return first, contact, bool(not contact.any())

    @property
    def _parts_guard(self) -> bool:
        """Whether a hand part other than a tip stops a guarded descent: the arm's force guard
        or the fingers' deflection guard is on."""
        return self.settings.force_guard is not None or self.settings.deflection_guard is not None

    def probe(self, xy) -> ProbeResult:
        mount = self._mount()
        safe_z = float(mount[2] + C.SAFE_TIP_HEIGHT - self._lowest_tip())
        top = np.array([xy[0], xy[1], safe_z, 0.0])
        top = np.minimum(np.maximum(top, self._mount_low), self._mount_high)  # np.clip's values
        guard = self._parts_guard
        frames = self.frames.world(PROBE, top, ("tips", "points" if guard else "tip_points"))
        tips = frames["tips"]
        lowest = tips[:, 2].min()
        floor_drop = float(lowest - C.TIP_RADIUS - TABLE_MARGIN)
        stop, contact, force_stop = self._guarded_stop(frames, floor_drop)
        at_stop = tips - np.array([0.0, 0.0, stop])
        seconds = (max(self._finger_time(PROBE), self._travel(mount, top))
                   + stop / PROBE_SPEED + stop / MOUNT_SPEED)
        self._write_hand(top, _PROBE_FINGERS, seconds)  # top is within the mount's range
        self._level = None
        self.tapper.level = None
        return ProbeResult(
            contact=contact, tips=at_stop, area=np.where(contact, NOMINAL_CONTACT_AREA, 0.0),
            stopped_on_contact=bool(force_stop or contact.any()), force_stop=force_stop,
            # at_stop[:, 2].min(): subtracting one number keeps the order of the heights
            stop_height=float(lowest - stop - C.TIP_RADIUS),
        )

    def tap(self, center, level: int) -> TapResult:
        center = self._go_to(center, level)
        contact, tips, _, _ = self._close(self._mount())
        self._set_hand(self._mount(), OPEN, float(CLOSED_J1 - OPEN[1]) / FINGER_SPEED)
        return TapResult(center=center, contact=contact, tips=tips,
                         area=np.where(contact, NOMINAL_CONTACT_AREA, 0.0))

    def grasp(self, center, level: int, rest_heights: np.ndarray | None = None) -> GraspResult:
        """Kinematic caging rule (see the class docstring); ``rest_heights`` has no effect:
        nothing moves, so the rule decides which object would have been held."""
        self._go_to(center, level)
        mount = self._mount()
        contact, tips, angles, touched, normals = self._close(mount, normals=True)
        for _ in range(RECENTRE_TRIES):
            if not contact.all():
                break
            centroid = tips[:, :2].mean(axis=0)
            if np.linalg.norm(centroid - mount[:2]) < 0.003:
                break
            mount = np.array([centroid[0], centroid[1], mount[2], mount[3]])
            self._set_hand(mount, OPEN, self._travel(self._mount(), mount))
            contact, tips, angles, touched, normals = self._close(mount, normals=True)
        caged = bool(contact.all() and touched[0] >= 0 and np.all(touched == touched[0]))
        lifted = np.zeros(len(self.scene.objects), bool)
        if caged:
            lifted[int(touched[0])] = bool(normals[:, 2].max() <= self.grasp_tilt_limit())
        fingers = np.tile(OPEN, (3, 1))
        fingers[:, 1] = angles
        up = mount + np.array([0.0, 0.0, LIFT_HEIGHT, 0.0])
        self._set_hand(up, fingers, LIFT_HEIGHT / LIFT_SPEED + HOLD_SECONDS)
        self._level = None
        self.tapper.level = None
        held = contact & lifted.any()
        on_object = contact & (touched >= 0)
        tilt = (float(np.degrees(np.arcsin(np.clip(normals[on_object, 2], -1, 1))).max())
                if on_object.any() else float("nan"))
        return GraspResult(caged=caged, contact=held,
                           area=np.where(contact, NOMINAL_CONTACT_AREA, 0.0), lifted=lifted,
                           surface_tilt=tilt)

    def grasp_tilt_limit(self) -> float:
        """Largest upward tilt of the surface under a caging tip (the z component of the
        object's outward normal there) that still lifts: sin(atan(mu)) - GRASP_TILT_OFFSET
        for the tip-object friction mu (the larger of tip and object friction, as MuJoCo
        pairs them; the object's when tips follow it)."""
        mu = tip_object_friction(self.settings.friction, self.settings.tip_friction)
        return math.sin(math.atan(mu)) - GRASP_TILT_OFFSET

    def joint_step(self, action: np.ndarray) -> np.ndarray:
        raise RuntimeError(
            "KinematicWorld answers primitive macro actions only; joint control needs "
            "fidelity='physics'"
        )

    def lift_clear(self) -> None:
        mount = self._mount()
        up = mount.copy()
        up[2] = mount[2] + C.SAFE_TIP_HEIGHT - self._lowest_tip()
        self._set_hand(up, OPEN, self._finger_time(OPEN) + self._travel(mount, up))
        self._level = None
        self.tapper.level = None

    def hover(self, xy) -> None:
        mount = self._mount()
        to = np.array([xy[0], xy[1], C.HOME_MOUNT[2], mount[3]])
        self._set_hand(to, self.data.qpos[self.hand.finger_qpos].copy(), self._travel(mount, to))

    # -- the pieces of a tap --------------------------------------------------------------------
    def _go_to(self, center, level: int) -> np.ndarray:
        """Tapper.go_to without dynamics: returns the center the hand ended on."""
        z = level_mount_z(level)
        center = np.asarray(center, float)[:2].copy()
        mount = self._mount()
        fresh = self._level is None or np.linalg.norm(mount[:2] - center) > 0.03
        if fresh:
            self.lift_clear()
            here = self._mount()
            over = np.array([center[0], center[1], here[2], wall_safe_yaw(center)])
            self._set_hand(over, OPEN, self._travel(here, over))
        for _ in range(BLOCKED_RETRIES + 1):
            mount = self._mount()
            target = np.array([center[0], center[1], z, mount[3]])
            if z < mount[2] - 0.002:  # a guarded descent
                frames = self.frames.world(OPEN, np.array([center[0], center[1], mount[2],
                                                           mount[3]]))
                # the first descent onto a candidate meets it with the force guard on (a
                # servo landing on a wide top stops it there); after that the object has
                # given way (physics pushes it down and aside): later descents pass
                moved, touching, force_stop = self._guarded_stop(frames, mount[2] - z,
                                                                 parts=fresh)
                fresh = False
                if force_stop:
                    target[2] = mount[2] - moved
                elif touching.any():  # an open tip landed on something: blocked
                    tips = frames["tips"]
                    away = tips[touching, :2].mean(axis=0) - center
                    center = center + BLOCKED_SHIFT * away / max(np.linalg.norm(away), 1e-6)
                    up = np.array([center[0], center[1], mount[2] - moved + 0.01, mount[3]])
                    self._set_hand(up, OPEN, moved / APPROACH_SPEED + self._travel(mount, up))
                    continue
            self._set_hand(target, OPEN, self._travel(mount, target, APPROACH_SPEED))
            break
        self._level = level
        self.tapper.level = level
        return center

    def _close(self, mount: np.ndarray, normals: bool = False):
        """Sweep every finger from the open pose towards CLOSED_J1 at ``mount``; returns
        contact (3,), tip positions (3, 3) at contact (else closed), J1 angles (3,) and the
        object each tip touched (3,) (-1 none); with ``normals`` also the object's surface
        normal at each contact (3, 3). The robot state is left for the caller."""
        span = float(CLOSED_J1 - OPEN[1])
        swept, geoms, tips, *rest = self.sweeper.sweep(OPEN, mount, span, normals)
        contact = geoms >= 0
        touched = np.where(contact, self._geom_object[geoms], -1)
        angles = OPEN[1] + swept
        self.data.time += float(swept.max()) / TAP_SPEED
        return (contact, tips, angles, touched, *rest)
