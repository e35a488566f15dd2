"""The World: what a task may ask of the simulated robot and bin.

dm_control's Physics/Task split: tasks compose a World with their memory components and never
touch ``data`` for control. A World is three parts: a ``BinScene`` (object draw, placement,
settle, ground truth, robot readings; shared by every backend), a ``Motion`` (how the hand
moves: ``ServoMotion`` through MuJoCo dynamics, or the twin's ``GeometricMotion``) and a lift
judge (which objects a grasp held). The paper's macro actions (probe, tap, grasp, ``go_to``)
are written once, here and in tactofind_envs.world.tapping / .grasping, against the Motion.

Ground truth (object positions) is offered for metrics and ``info`` only; the robot-side
answers (contacts, fingertip positions, contact area, joints) are what observations are made of.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world.grasping import cage_and_lift
from tactofind_envs.world.tapping import Tapper

TIPPED_DEGREES = 30.0  # an object whose up axis turned more than this has tipped over


@dataclass
class ProbeResult:
    """A guarded vertical probe: which tips touched and where the lowest tip stopped."""

    contact: np.ndarray  # (3,) bool, fingertips that reported contact
    tips: np.ndarray  # (3, 3) m, tip positions at first contact (else at the bottom)
    area: np.ndarray  # (3,) cm^2, contact-area proxy when the descent stopped
    stopped_on_contact: bool  # a fingertip touch (or a force or deflection guard) stopped it
    force_stop: bool  # a guard (force or deflection), not a fingertip, stopped it
    stop_height: float  # m, lowest tip surface above the table when the descent stopped


@dataclass
class TapResult:
    """One radial tap at a level: the center the hand used, contacts and tip positions."""

    center: np.ndarray  # (2,) m, where the hand ended up (moved when the approach was blocked)
    contact: np.ndarray  # (3,) bool
    tips: np.ndarray  # (3, 3) m, tip positions at each finger's first contact
    area: np.ndarray  # (3,) cm^2


@dataclass
class GraspResult:
    """A caging grasp, lift and hold: what the robot sensed and which objects stayed up."""

    caged: bool  # every tip touched with enough contact area before the lift
    contact: np.ndarray  # (3,) bool after the hold
    area: np.ndarray  # (3,) cm^2 when the lift started
    lifted: np.ndarray  # (K,) bool, ground truth: objects held SUCCESS_LIFT up the whole hold
    #: deg, ground truth for diagnosis: the steepest upward tilt of an object's surface under
    #: a tip when the lift began (tactofind_envs.world.grasping.surface_tilt); NaN if none touched
    surface_tilt: float = float("nan")


class World:
    """The robot, the bin and its objects, behind the macro actions of the paper's system.

    ``bin_scene`` (BinScene), ``motion`` (Motion) and ``judge`` (a lift judge,
    tactofind_envs.world.judges) make a backend; PhysicsWorld and KinematicWorld pick them.
    """

    def __init__(self, bin_scene, motion, judge):
        self.bin_scene = bin_scene
        self.motion = motion
        self.judge = judge
        self.substep_callback = None  # called after every substep of a macro action (video)
        self.tapper = Tapper(motion)

    # -- the scene's parts, as the env and the tests read them ------------------------------
    settings = property(lambda self: self.bin_scene.settings)
    pool = property(lambda self: self.bin_scene.pool)
    model = property(lambda self: self.bin_scene.model)
    data = property(lambda self: self.bin_scene.data)
    hand = property(lambda self: self.bin_scene.hand)
    sensing = property(lambda self: self.bin_scene.sensing)
    #: the compiled MuJoCo scene (model and the objects' bodies and geoms)
    scene = property(lambda self: self.bin_scene.compiled)
    #: this episode's objects (assets), in the order drawn
    objects = property(lambda self: self.bin_scene.objects)
    placements = property(lambda self: self.bin_scene.placements)
    #: physics substeps per joint-control step
    frame_skip = property(lambda self: self.bin_scene.frame_skip)

    @property
    def dt(self) -> float:
        """Seconds of simulated time per joint-control step."""
        return self.bin_scene.dt

    @property
    def on_model_change(self):
        """Called with no arguments when a new model is loaded (the env closes its renderer)."""
        return self.bin_scene.on_model_change

    @on_model_change.setter
    def on_model_change(self, callback) -> None:
        self.bin_scene.on_model_change = callback

    def reset(self, rng: np.random.Generator, options: dict | None = None) -> None:
        """Draw objects and resting poses, park the hand, let the objects settle."""
        self.bin_scene.reset(rng, options, self.substep_callback)
        self.motion.bind(self.bin_scene, self.substep_callback)
        self.tapper = Tapper(self.motion)
        self.mark_start()

    def set_island_sleep(self, on: bool) -> None:
        self.bin_scene.set_island_sleep(on)

    def present_alone(self, index: int) -> None:
        """Object ``index`` alone at the bin center in its most likely resting pose (yaw 0),
        the others parked on the table outside the bin; the objects settle. The paper's
        presentation of the target before identification."""
        self.motion.place_objects(self.bin_scene.presentation(index, self.motion.drop_clearance))

    def restore_placements(self) -> None:
        """Put the objects back at this episode's bin poses (drawn at reset)."""
        self.motion.restore_objects()

    # -- macro actions ------------------------------------------------------------------------
    def probe(self, xy) -> ProbeResult:
        """Hand above (x, y) at a safe height, guarded descent, lift back."""
        motion = self.motion
        lowest_now = motion.tip_positions()[:, 2].min() - C.TIP_RADIUS
        safe_z = float(motion.mount_position()[2] + C.SAFE_TIP_HEIGHT - lowest_now)
        motion.move_fingers(C.PROBE_FINGER_POSE)
        motion.move_mount((xy[0], xy[1], safe_z), yaw=0.0)
        result = motion.descend()
        motion.move_mount((xy[0], xy[1], safe_z))
        self.tapper.level = None  # the hand left any tapping position
        stop = float(result.tips[:, 2].min() - C.TIP_RADIUS)
        return ProbeResult(result.contact, result.tips, result.area, result.stopped_on_contact,
                           result.force_stop, stop)

    def tap(self, center, level: int) -> TapResult:
        """Open hand on ``center`` at tap ``level``, close until each finger touches, open."""
        center = self.tapper.go_to(center, level)
        result = self.tapper.tap()
        return TapResult(center, result.contact, result.tips, result.area)

    def grasp(self, center, level: int, rest_heights: np.ndarray | None = None) -> GraspResult:
        """Caging grasp on ``center`` at ``level``, lift and hold; reports the objects held
        SUCCESS_LIFT above ``rest_heights`` (default: their heights before the grasp)."""
        rest = self.object_positions()[:, 2].copy() if rest_heights is None else rest_heights
        attempt = cage_and_lift(self.tapper, center, level, self.settings.grasp_squeeze,
                                lambda: self.judge.surface_tilt(self.bin_scene, self.motion))
        contact, lifted = self.judge.judge(self.bin_scene, self.motion, rest)
        return GraspResult(attempt.caged, contact, attempt.contact_area, lifted,
                           attempt.surface_tilt)

    def joint_step(self, action: np.ndarray) -> np.ndarray:
        """Joint control: move every setpoint by a delta, run one control period; returns the
        (3,) contacts latched over the period."""
        return self.motion.joint_step(action)

    def lift_clear(self) -> None:
        """Open the fingers and lift the hand clear of every object."""
        self.tapper.lift_clear()

    def hover(self, xy) -> None:
        """Hand at its home height above (x, y)."""
        self.motion.move_mount((xy[0], xy[1], C.HOME_MOUNT[2]))

    # -- robot readings -----------------------------------------------------------------------
    def read_contacts(self, data) -> np.ndarray:
        """Binary contact per fingertip now (threshold and force noise; no latency)."""
        return self.bin_scene.read_contacts(data)

    def robot_observation(self, contact: np.ndarray, area: np.ndarray | None = None) -> dict:
        """The robot keys of every task's observation (see ``robot_observation_space``):
        ``contact`` as the action reported it, each contact's area from the reading that
        reported it (``Motion.reading_area``; ``area``: the macro action's, for the twin)."""
        return self.bin_scene.robot_observation(contact, self.motion.reading_area(contact, area))

    def tip_positions(self) -> np.ndarray:
        """(3, 3) fingertip centers, world frame (forward kinematics, sensing noise), m."""
        return self.bin_scene.tip_positions()

    # -- ground truth, for info and metrics only ----------------------------------------------
    def object_positions(self) -> np.ndarray:
        """(K, 3) object centers of mass, m."""
        return self.bin_scene.object_positions()

    def object_up_axes(self) -> np.ndarray:
        """(K, 3) unit vectors: each object's body z axis in the world frame."""
        return self.bin_scene.object_up_axes()

    def object_displacements(self) -> np.ndarray:
        """(K,) horizontal distance each object moved since ``mark_start()``, m."""
        delta = self.object_positions() - self.initial_object_positions
        return np.linalg.norm(delta[:, :2], axis=1)

    def mark_start(self) -> None:
        """The episode's reference object poses (displacements and tipping count from here)."""
        self.initial_object_positions = self.object_positions()
        self.initial_up_axes = self.object_up_axes()

    def motion_metrics(self) -> dict:
        """How much the episode disturbed the bin: ``displacement`` (m, mean horizontal
        motion), ``max_displacement`` (m), ``tipped`` (objects whose up axis turned more than
        TIPPED_DEGREES)."""
        moved = self.object_displacements()
        cos = np.clip(np.sum(self.object_up_axes() * self.initial_up_axes, axis=1), -1.0, 1.0)
        return {
            "displacement": float(moved.mean()),
            "max_displacement": float(moved.max()),
            "tipped": int(np.sum(np.degrees(np.arccos(cos)) > TIPPED_DEGREES)),
        }
