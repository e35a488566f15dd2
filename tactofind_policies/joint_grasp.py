"""The caging grasp in joint control: Grasp-v1's scripted grasp as 13 setpoint deltas per step.

Grasp-v1 in primitive control runs the whole cage (go to the center, close each finger until
it touches, squeeze, lift) as one action. In joint control an agent sends 50 ms setpoint
deltas (mount x, y, z, yaw, nine finger joints), so the scripted method needs a form that acts
step by step. ``JointCagingGraspPolicy`` is that form, and the teacher the learned joint-control
grasp is cloned from (``tactofind_policies.rl.warm_start``). It is memoryless: each action is a
function of the current observation only (mount and finger joint readings, latched contacts,
contact areas, fingertip positions, the center estimate), so a feed-forward policy network can
represent it exactly. The phase shows in the readings:

| readings | action |
|---|---|
| every tip touching | squeeze (J1 + ``SQUEEZE``) until every contact area reaches ``LIFT_AREA``, then lift |
| a tip touching, or at the grasp height | close each free finger 0.1 rad; none caged: open, rise 1 cm |
| fingers not open | open them |
| otherwise | over the center (1 cm per step), to the wall-safe yaw, down to the grasp height |

The contact area grows with the grip force; the lift is ``LIFT_STEP`` per step; a finger that
touches holds while the others close; after a failed cage the approach starts again.

The grasp height is ``DEFAULT_GRASP_LEVEL``'s, the primitive grasp's (tips 1.5 cm above the
table). Measured on development scenes (Grasp-v0 seeds 600,000..600,079) it lifts 64 % (51 of
80) where the primitive grasp lifts 84 % (67). The primitive remembers what a memoryless rule
cannot: it re-centers on the three contacts and closes again, and counts its squeeze on its own
setpoints, which a joint-control observation does not carry. Failures are mostly objects that
roll or slide out of the squeeze, and tall objects on which the palm lands before the tips
reach the grasp height. Variants tried on the same scenes (squeezing only the light tips,
capping the squeeze, holding after a 15 cm lift) lifted 64 % as well. The parameters were set
on development seeds only.
"""

from __future__ import annotations

import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world.servo import JOINT_DELTA
from tactofind_envs.world.tapping import CLOSED_J1, level_mount_z, wall_safe_yaw
from tactofind_policies.base import ScriptedPolicy
from tactofind_policies.grasping import DEFAULT_GRASP_LEVEL

LIFT_AREA = 0.3  # cm^2 on every tip before the lift (the primitive lifts after 0.12-0.24 rad)
SQUEEZE = 0.06  # rad per step on every J1 while squeezing (the primitive's squeeze step)
LIFT_STEP = 0.005  # m per 50 ms step: 0.1 m/s, the primitive's lift speed
CLOSE_STEP = 0.1  # rad per step on J1 of a finger not yet touching (2 rad/s)
MOUNT_STEP = 0.01  # m per step over the table
YAW_STEP = 0.05  # rad per step
AT_HEIGHT = 0.004  # m: the mount within this of the grasp height counts as there
OPEN_TOLERANCE = 0.05  # rad: fingers within this of the open pose count as open
OPEN = np.tile(C.OPEN_FINGER_POSE, C.NUM_FINGERS)


class JointCagingGraspPolicy(ScriptedPolicy):
    """Grasp-v1, ``control="joint"``: the caging grasp as setpoint deltas (module docstring)."""

    def __init__(self, level: int = DEFAULT_GRASP_LEVEL):
        super().__init__()
        self.grasp_z = level_mount_z(level)

    def act(self, obs: dict, state) -> np.ndarray:
        joints = np.asarray(obs["joints"], float)
        mount, fingers = joints[:4], joints[4:]
        contact = np.asarray(obs["contact"]) > 0.5
        area = np.asarray(obs["contact_area"], float)
        center = np.asarray(obs["center"], float)
        j1 = fingers.reshape(C.NUM_FINGERS, 3)[:, 1]
        to_open = np.clip(OPEN - fingers, -CLOSE_STEP, CLOSE_STEP)
        at_height = mount[2] < self.grasp_z + AT_HEIGHT
        delta = np.zeros(len(C.ROBOT_ACTUATORS))
        if contact.all():
            if not at_height or area.min() >= LIFT_AREA:
                delta[2] = LIFT_STEP
            else:
                delta[4:] = _j1_deltas(np.full(C.NUM_FINGERS, SQUEEZE))
        elif contact.any() or at_height:
            free = ~contact & (j1 < CLOSED_J1)
            if free.any():
                delta[4:] = _j1_deltas(np.where(free, CLOSE_STEP, 0.0))
            else:  # closed without caging it: open, rise, try again
                delta[4:] = to_open
                delta[2] = MOUNT_STEP
        elif np.abs(to_open).max() > OPEN_TOLERANCE:
            delta[4:] = to_open
        else:
            offset = center - mount[:2]
            turn = wall_safe_yaw(center) - mount[3]
            delta[:2] = np.clip(offset, -MOUNT_STEP, MOUNT_STEP)
            delta[3] = np.clip(turn, -YAW_STEP, YAW_STEP)
            if np.linalg.norm(offset) < MOUNT_STEP and abs(turn) < YAW_STEP:
                delta[2] = np.clip(self.grasp_z - mount[2], -MOUNT_STEP, MOUNT_STEP)
            delta[4:] = to_open
        return np.clip(delta / JOINT_DELTA, -1.0, 1.0).astype(np.float32)


def _j1_deltas(j1: np.ndarray) -> np.ndarray:
    """Nine finger deltas that move only each finger's J1."""
    deltas = np.zeros((C.NUM_FINGERS, 3))
    deltas[:, 1] = j1
    return deltas.reshape(-1)
