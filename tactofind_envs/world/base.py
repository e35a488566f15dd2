"""The World interface: what a task may ask of the simulated robot and bin.

dm_control's Physics/Task split: a World owns the model, the data, the hand, its controllers
and the sensing model, and answers the paper's macro actions; tasks compose a World with their
memory components and never touch ``data`` for control. A second backend (the kinematic twin)
is a new subclass, not edits in every task.

Ground truth (object positions) is offered for metrics and ``info`` only; the robot-side
answers (contacts, fingertip positions, contact area, joints) are what observations are made of.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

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
    #: a tip when the lift began (tactofind_envs.grasping.surface_tilt); NaN if none touched
    surface_tilt: float = float("nan")


class World(abc.ABC):
    """The robot, the bin and its objects, behind the macro actions of the paper's system."""

    #: seconds of simulated time per joint-control step
    dt: float
    #: physics substeps per joint-control step
    frame_skip: int

    @abc.abstractmethod
    def reset(self, rng: np.random.Generator, options: dict | None = None) -> None:
        """Draw objects and resting poses, park the hand, let the objects settle."""

    @abc.abstractmethod
    def present_alone(self, index: int) -> None:
        """Object ``index`` alone at the bin center in its most likely resting pose (yaw 0),
        the others parked on the table outside the bin; the objects settle. The paper's
        presentation of the target before identification."""

    @abc.abstractmethod
    def restore_placements(self) -> None:
        """Put the objects back at this episode's bin poses (drawn at reset) and settle."""

    # -- macro actions ------------------------------------------------------------------------
    @abc.abstractmethod
    def probe(self, xy) -> ProbeResult:
        """Hand above (x, y) at a safe height, guarded descent, lift back."""

    @abc.abstractmethod
    def tap(self, center, level: int) -> TapResult:
        """Open hand on ``center`` at tap ``level``, close until each finger touches, open."""

    @abc.abstractmethod
    def grasp(self, center, level: int, rest_heights: np.ndarray | None = None) -> GraspResult:
        """Caging grasp on ``center`` at ``level``, lift and hold; reports the objects held
        SUCCESS_LIFT above ``rest_heights`` (default: their heights before the grasp)."""

    @abc.abstractmethod
    def joint_step(self, action: np.ndarray) -> np.ndarray:
        """Joint control: move every setpoint by a delta, run one control period; returns the
        (3,) contacts latched over the period."""

    @abc.abstractmethod
    def lift_clear(self) -> None:
        """Open the fingers and lift the hand clear of every object."""

    @abc.abstractmethod
    def hover(self, xy) -> None:
        """Hand at its home height above (x, y)."""

    # -- robot readings -----------------------------------------------------------------------
    @abc.abstractmethod
    def robot_observation(self, contact: np.ndarray, area: np.ndarray | None = None) -> dict:
        """The robot keys of every task's observation (see ``robot_observation_space``)."""

    @abc.abstractmethod
    def tip_positions(self) -> np.ndarray:
        """(3, 3) fingertip centers, world frame (forward kinematics), m."""

    # -- ground truth, for info and metrics only ----------------------------------------------
    @abc.abstractmethod
    def object_positions(self) -> np.ndarray:
        """(K, 3) object centers of mass, m."""

    @abc.abstractmethod
    def object_up_axes(self) -> np.ndarray:
        """(K, 3) unit vectors: each object's body z axis in the world frame."""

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
