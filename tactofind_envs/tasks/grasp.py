"""TactoFind/Grasp-v0: lift a localized object by caging it with the three fingers."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.base_env import TactoFindEnv, check_range
from tactofind_envs.grasping import SUCCESS_LIFT, HoldTimer, cage_and_lift, hold_lifted
from tactofind_envs.tapping import Tapper

GRASP_LEVELS = 10  # grasp heights: fingertips 1.5 .. 10.5 cm above the table
SHIFT = 0.01  # m, one shift action moves the centre estimate this far
JOINT_HORIZON = 300  # 15 s at 50 ms


class GraspEnv(TactoFindEnv):
    """Grasp and lift object 0 (of ``num_objects``, default 1) from its localized centre.

    The hand starts above the object's localized centre (true centre plus Gaussian noise of
    ``localization_noise`` m per axis, default 0.01). Success: the object's centre rises at
    least 10 cm above its resting height and stays there for 1 s.

    ## Action space
    ``control="primitive"``: ``Discrete(14)``.

    | action | meaning |
    |---|---|
    | 0..9 | caging grasp at level h: fingers open with the tips 1.5 + h cm above the table, close until each touches, squeeze (+0.12..0.24 rad on J1 until every tip reports >= 0.02 cm^2 of contact area), lift 15 cm at 0.1 m/s, hold 1 s; ends the episode |
    | 10..13 | shift the centre estimate by +x, -x, +y, -y 1 cm (the hand moves on the grasp) |

    ``control="joint"``: ``Box(-1, 1, (13,))`` setpoint deltas as in every task (clipped);
    the episode ends on success or after 300 steps (15 s).

    ## Observation space (``Dict`` of flat ``Box``)
    Robot keys (tip_pos 9 m, contact 3, contact_area 3 cm^2, joints 13) and ``centre`` (2, m:
    the current centre estimate).

    ## Reward
    ``reward_progress``: 10 x increase of min(lift, 0.1 m) of the object (potential
    difference); ``reward_success`` +1; ``reward_time`` -0.005 per simulated second.

    ## Info
    At the end: ``is_success``, ``lift`` (m, object height gain at the end of the hold),
    ``caged`` (primitive: all tips touched with enough area), ``displacement`` (m).

    ## Version History
    - v0: initial release.
    """

    def __init__(self, num_objects: int = 1, localization_noise: float = 0.01, **kwargs):
        super().__init__(num_objects=num_objects, **kwargs)
        EzPickle.__init__(self, num_objects=num_objects, localization_noise=localization_noise,
                          **kwargs)
        self.localization_noise = check_range("localization_noise", localization_noise, 0.0, 0.05)
        obs = self.robot_observation_space()
        obs["centre"] = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Dict(obs)
        if self.control == "primitive":
            self.action_space = spaces.Discrete(GRASP_LEVELS + 4)
        else:
            self.action_space = self.joint_action_space()

    def reset(self, *, seed=None, options=None):
        self.reset_scene(seed=seed, options=options)
        truth = self.initial_object_positions[0]
        self.centre = truth[:2] + self.np_random.normal(0.0, self.localization_noise, 2)
        self.rest_height = float(truth[2])
        self.tapper = Tapper(self.controller)
        self.controller.move_mount((self.centre[0], self.centre[1], C.HOME_MOUNT[2]))
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._lift_potential = 0.0
        self._hold = HoldTimer()
        self._steps = 0
        return self._observation(), {}

    def action_masks(self) -> np.ndarray:
        return np.ones(self.action_space.n if self.control == "primitive" else 1, bool)

    def _observation(self):
        obs = self.robot_observation(self._contact)
        obs["centre"] = self.centre.astype(np.float32)
        return obs

    def lift(self) -> float:
        return float(self.object_positions()[0, 2] - self.rest_height)

    def _task_step(self, action):
        t0 = self.data.time
        self._steps += 1
        info = {"reward_success": 0.0}
        done = False
        if self.control == "primitive":
            if action < GRASP_LEVELS:
                attempt = cage_and_lift(self.tapper, self.centre, int(action))
                self._contact = self.read_contacts(self.data)
                rest = np.array([self.rest_height])
                success = bool(hold_lifted(self.controller, lambda: self.object_positions()[:1, 2],
                                           rest)[0])
                info["caged"] = attempt.caged
                done = True
            else:
                shift = {10: (SHIFT, 0), 11: (-SHIFT, 0), 12: (0, SHIFT), 13: (0, -SHIFT)}[action]
                self.centre = np.clip(self.centre + shift, -C.BIN_HALF_SIZE, C.BIN_HALF_SIZE)
        else:
            self._contact = self.apply_joint_action(action)
            success = self._hold.update(self.lift() >= SUCCESS_LIFT, self.data.time)
            done = success or self._steps >= JOINT_HORIZON
        potential = 10.0 * float(np.clip(self.lift(), 0.0, SUCCESS_LIFT))
        info["reward_progress"] = potential - self._lift_potential
        self._lift_potential = potential
        metrics = None
        if done:
            metrics = {"is_success": bool(success), "lift": self.lift(),
                       "displacement": float(self.object_displacements().mean())}
        return self.finish_step(info, t0, metrics)
