"""The motion interface: how the hand moves, under the macro-action algorithms.

Probe, tap, relocalize, grasp and ``go_to`` are written once (``tactofind_envs.world.base``,
``tactofind_envs.world.tapping``, ``tactofind_envs.world.grasping``) against these moves; a backend
answers them its own way. Two implementations: ``ServoMotion`` (MuJoCo dynamics through the
actuators, ``tactofind_envs.world.servo``) and ``GeometricMotion`` (the kinematic twin: rays
and swept fingers, ``tactofind_envs.world.geometric``).
"""

from __future__ import annotations

import abc

import numpy as np

from tactofind_envs.world.controllers import (
    FINGER_SPEED,
    MOUNT_SPEED,
    PROBE_SPEED,
    TAP_SPEED,
    ContactResult,
)


class Motion(abc.ABC):
    """The hand's moves on one scene (``bind``), in the robot's terms: mount setpoints, finger
    joint targets, guarded stops on what the fingertips report."""

    #: m above its resting height an object is put down at (physics drops it and lets it
    #: settle; the twin writes resting poses)
    drop_clearance: float

    @abc.abstractmethod
    def bind(self, bin_scene, on_substep=None) -> None:
        """Work on this scene (a ``BinScene`` after its reset); ``on_substep()`` is called
        after every change of the hand's state (video frames)."""

    # -- readings ---------------------------------------------------------------------------
    @abc.abstractmethod
    def mount_position(self) -> np.ndarray:
        """(4,) mount x, y, z (m) and yaw (rad), from the joint readings."""

    @property
    @abc.abstractmethod
    def mount_setpoint(self) -> np.ndarray:
        """(4,) where the mount is being held (x, y, z, yaw)."""

    @abc.abstractmethod
    def tip_positions(self) -> np.ndarray:
        """(3, 3) fingertip centers from the joint readings (forward kinematics), m."""

    @abc.abstractmethod
    def contact_area(self) -> np.ndarray:
        """(3,) contact-area proxy per fingertip now, cm^2."""

    def reading_area(self, contact: np.ndarray, area: np.ndarray | None = None) -> np.ndarray:
        """(3,) cm^2 an observation reports with ``contact``: each tip's area from the reading
        its contact came from, 0 where no contact. Here (the twin, whose contacts and areas
        come from one geometric stop) ``area`` as the move reported it, else now's."""
        return np.where(contact, self.contact_area() if area is None else area, 0.0)

    # -- moves ------------------------------------------------------------------------------
    @abc.abstractmethod
    def move_mount(self, xyz=None, yaw: float | None = None, speed: float = MOUNT_SPEED,
                   guard: bool = False) -> ContactResult:
        """Straight mount move to (x, y, z) [and yaw] (None keeps the setpoint's); with
        ``guard`` it stops on the first fingertip contact (or guard) it learns of."""

    @abc.abstractmethod
    def descend(self, speed: float = PROBE_SPEED) -> ContactResult:
        """Guarded descent straight down until a fingertip touches, or the tips are
        TABLE_MARGIN above the table."""

    @abc.abstractmethod
    def move_fingers(self, pose, speed: float = FINGER_SPEED) -> None:
        """Unguarded move of every finger to ``pose`` ((3,) per finger or (3, 3))."""

    @abc.abstractmethod
    def close_fingers(self, closed_pose, speed: float = TAP_SPEED) -> ContactResult:
        """Sweep every finger towards ``closed_pose``; each stops on its own first contact."""

    @abc.abstractmethod
    def tighten(self, j1_step: float) -> None:
        """Move every finger's J1 target ``j1_step`` rad further closed (a squeeze)."""

    @abc.abstractmethod
    def hold(self, seconds: float) -> None:
        """Keep every setpoint for ``seconds``."""

    @abc.abstractmethod
    def joint_step(self, action: np.ndarray) -> np.ndarray:
        """Joint control: every setpoint moved by a delta, one control period; returns the
        (3,) contacts latched over the period."""

    # -- the objects ------------------------------------------------------------------------
    @abc.abstractmethod
    def place_objects(self, placements) -> None:
        """Put the objects at these poses (``scene.Placement``, one per object) and let them
        come to rest."""

    @abc.abstractmethod
    def restore_objects(self) -> None:
        """The objects back at this episode's resting poses in the bin."""
