"""What the robot can read off the hand: fingertip positions, contacts, contact area, joints.

Everything here is available on the real system (forward kinematics from joint encoders, the
GelSight tips read as binary contact and contact area); nothing reads object state.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from tactofind_envs import constants as C


class Hand:
    """Index lookups for the D'Claw and its mount in a compiled scene, done once per model."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        joint_ids = [model.joint(n).id for n in C.ROBOT_JOINTS]
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in joint_ids])
        n = len(self.qpos_adr)  # the robot's joints come first in the scene: read them as a slice
        self.qpos_slice = (slice(int(self.qpos_adr[0]), int(self.qpos_adr[0]) + n)
                           if np.array_equal(self.qpos_adr, self.qpos_adr[0] + np.arange(n))
                           else self.qpos_adr)
        self.mount_qpos = self.qpos_adr[:4]
        self.finger_qpos = self.qpos_adr[4:].reshape(3, 3)
        self.actuators = np.array([model.actuator(n).id for n in C.ROBOT_ACTUATORS])
        self.mount_act = self.actuators[:4]
        self.finger_act = self.actuators[4:].reshape(3, 3)
        self.ctrl_low = model.actuator_ctrlrange[self.actuators, 0].copy()
        self.ctrl_high = model.actuator_ctrlrange[self.actuators, 1].copy()
        touch_ids = [model.sensor(n).id for n in C.TOUCH_SENSORS]
        self.touch_adr = np.array([model.sensor_adr[i] for i in touch_ids])
        # a slice reads faster than fancy indexing, every substep of a guarded move
        contiguous = np.array_equal(self.touch_adr, self.touch_adr[0] + np.arange(len(touch_ids)))
        self.touch_slice = (slice(self.touch_adr[0], self.touch_adr[-1] + 1) if contiguous
                            else self.touch_adr)
        self.tip_sites = np.array([model.site(n).id for n in C.TIP_SITES])
        self.tip_geoms = np.array([model.geom(n).id for n in C.TIP_GEOMS])
        mount_x = self.actuators[0]
        # Velocity feed-forward gain kv / kp of the mount's PD servo (s).
        self.mount_lead = -model.actuator_biasprm[mount_x, 2] / model.actuator_gainprm[mount_x, 0]

    def tip_positions(self, data: mujoco.MjData) -> np.ndarray:
        """(3, 3) fingertip centers in the world frame (forward kinematics), m."""
        return data.site_xpos[self.tip_sites]  # fancy indexing: already a copy

    def touch_forces(self, data: mujoco.MjData) -> np.ndarray:
        """(3,) normal force inside each fingertip's sensing volume, N."""
        return data.sensordata[self.touch_adr].copy()

    def contact_area(self, data: mujoco.MjData) -> np.ndarray:
        """(3,) contact-area proxy per fingertip, cm^2.

        The elastomer of a GelSight tip deforms where it touches; here each contact of a tip
        geom contributes the area of the spherical cap 2 pi r d that a tip of radius r pressed
        to depth d would flatten (MuJoCo's soft-contact penetration stands in for the gel's).
        """
        ncon = data.ncon
        # no force in any sensing volume: no tip contact either (the sites wrap the tips)
        if ncon == 0 or not data.sensordata[self.touch_slice].any():
            return np.zeros(C.NUM_FINGERS)
        geoms = data.contact.geom[:ncon]
        depth = np.maximum(-data.contact.dist[:ncon], 0.0)
        on_tip = (geoms[:, :, None] == self.tip_geoms).any(axis=1)  # (ncon, 3)
        return (2e4 * math.pi * C.TIP_RADIUS) * (depth @ on_tip)

    def joint_positions(self, data: mujoco.MjData) -> np.ndarray:
        """(13,) mount x, y, z (m), yaw (rad), then the nine finger joints (rad)."""
        return data.qpos[self.qpos_slice].copy()

    def finger_joints(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.finger_qpos].copy()

    def mount_position(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.mount_qpos].copy()

    def set_home(self, data: mujoco.MjData, mount=C.HOME_MOUNT, fingers=C.PROBE_FINGER_POSE):
        """Put the hand at rest in a pose (used by reset only, before physics runs)."""
        data.qpos[self.mount_qpos] = mount
        data.qpos[self.finger_qpos] = np.asarray(fingers)[None, :]
        data.qvel[self.dof_adr] = 0.0
        data.ctrl[self.mount_act] = mount
        data.ctrl[self.finger_act] = np.asarray(fingers)[None, :]
