"""ServoMotion: the physics backend's motion, MuJoCo dynamics through the hand's actuators.

Every move is a guarded-move controller's (tactofind_envs.world.controllers.Controller): setpoints
swept at finite speeds, position servos of finite gain, stops on the sensing model's late
contact readings. Objects are put down above their resting height and settle under gravity.
"""

from __future__ import annotations

import numpy as np

from tactofind_envs.world import scene
from tactofind_envs.world.bin_scene import SETTLE_SECONDS
from tactofind_envs.world.controllers import (
    FINGER_SPEED,
    MOUNT_SPEED,
    PROBE_SPEED,
    TAP_SPEED,
    ContactResult,
    Controller,
)
from tactofind_envs.world.motion import Motion

# Joint control: largest change of each setpoint per env step (action 1.0).
JOINT_DELTA = np.array([0.01, 0.01, 0.01, 0.05] + [0.1] * 9)


class ServoMotion(Motion):
    """Moves through the actuators; ``controller`` is the Controller of the bound scene."""

    drop_clearance = scene.DROP_CLEARANCE

    def bind(self, bin_scene, on_substep=None) -> None:
        self.bin_scene = bin_scene
        self.controller: Controller = bin_scene.servo(on_substep)
        self._hand, self._data = bin_scene.hand, bin_scene.data

    # -- readings ---------------------------------------------------------------------------
    def mount_position(self) -> np.ndarray:
        return self._hand.mount_position(self._data)

    @property
    def mount_setpoint(self) -> np.ndarray:
        return self.controller.mount_setpoint

    def tip_positions(self) -> np.ndarray:
        return self._hand.tip_positions(self._data)

    def contact_area(self) -> np.ndarray:
        return self.controller.reported_area()

    def reading_area(self, contact: np.ndarray, area: np.ndarray | None = None) -> np.ndarray:
        """Each contact's area from the reading that reported it (the sensing model's memory),
        not the latest reading's: a false contact is gone a frame later, a real one is not."""
        return self.bin_scene.sensing.contact_area(contact)

    # -- moves ------------------------------------------------------------------------------
    def move_mount(self, xyz=None, yaw: float | None = None, speed: float = MOUNT_SPEED,
                   guard: bool = False) -> ContactResult:
        return self.controller.move_mount(xyz, yaw, speed, guard)

    def descend(self, speed: float = PROBE_SPEED) -> ContactResult:
        return self.controller.descend(speed)

    def move_fingers(self, pose, speed: float = FINGER_SPEED) -> None:
        self.controller.move_fingers(pose, speed)

    def close_fingers(self, closed_pose, speed: float = TAP_SPEED) -> ContactResult:
        return self.controller.close_fingers(closed_pose, speed)

    def tighten(self, j1_step: float) -> None:
        setpoint = self.controller.finger_setpoint.reshape(3, 3)
        setpoint[:, 1] += j1_step
        self.controller.finger_setpoint = setpoint.reshape(-1)

    def hold(self, seconds: float) -> None:
        self.controller.hold(seconds)

    def joint_step(self, action: np.ndarray) -> np.ndarray:
        """The contacts of every reading received during the control period (latched)."""
        action = np.minimum(np.maximum(np.asarray(action, np.float64), -1.0), 1.0)
        sensing = self.bin_scene.sensing
        sensing.start_latch()
        self.controller.step_setpoints(action * JOINT_DELTA, self.bin_scene.frame_skip)
        return sensing.latched.copy()

    # -- the objects ------------------------------------------------------------------------
    def place_objects(self, placements, settle: float = SETTLE_SECONDS) -> None:
        scene.apply_placements(self.bin_scene.compiled, self._data, placements)
        self.controller.hold(settle)

    def restore_objects(self) -> None:
        """Drop the objects again at this episode's bin placements (drawn at reset) and settle."""
        self.place_objects(self.bin_scene.placements)
