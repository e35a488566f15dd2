"""TactoFind/Identify-v0: name the target among N candidates by tapping them."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.base_env import SETTLE_SECONDS, TactoFindEnv, check_range
from tactofind_envs.scene import Placement, apply_placements, quat_mul, yaw_quat
from tactofind_envs.tapping import MAX_LEVELS, TAP_BASE, TAP_STEP, TapBuffer, Tapper, tap_object_up

SLOTS = MAX_LEVELS * 3
INVALID_COST = 0.01
JOINT_HORIZON = 600  # 30 s at 50 ms
PARK_X = 0.6  # m, objects waiting outside the bin stand on the table here


class IdentifyEnv(TactoFindEnv):
    """Identify the target object among ``num_objects`` movable candidates by radial tapping.

    The paper's protocol: at reset the hand first taps the target alone at a known pose (bin
    centre, its most likely resting pose, yaw 0) with the reference tapping routine; that touch
    sequence is the ``target_*`` observation. Then all candidates (the target among them) are
    placed at random poses in the bin, and the agent gets their localized centres (true centre
    plus Gaussian noise of ``localization_noise`` m per axis, default 0.01).

    ## Action space
    ``control="primitive"``: ``Discrete(N * 20 + N + N)`` for N candidates.

    | action | meaning |
    |---|---|
    | j * 20 + h | tap candidate j at level h: hand on j's centre estimate, fingers open with the tips 1.5 + h cm above the table at the lowest point of their sweep, close until each finger touches (2 rad/s), record the fingertip positions, open |
    | 20N + j | relocalize candidate j: centre <- 0.5 centre + 0.5 mean(last tap's contacts) |
    | 21N + j | declare candidate j the target; ends the episode |

    Relocalizing a candidate whose last tap touched nothing is a no-op costing 0.01
    (``action_masks()``).

    ``control="joint"``: ``Box(-1, 1, (13 + N,))``: the 13 setpoint deltas of every task
    (clipped), then N votes; contacts are recorded for the candidate nearest the fingertip at
    the nearest level; after 600 steps (30 s) the env declares the candidate with the largest
    summed vote.

    ## Observation space (``Dict`` of flat ``Box``)
    The robot keys of every task (tip_pos 9 m, contact 3, contact_area 3 cm^2, joints 13) and:

    | key | shape | unit | meaning |
    |---|---|---|---|
    | target_points | 180 | m | target's contact points, a slot per (level, finger), world frame |
    | target_mask | 60 | 0/1 | which target slots hold a point |
    | candidate_points | N*180 | m | the same for each candidate |
    | candidate_mask | N*60 | 0/1 | |
    | candidate_centres | 2N | m | current centre estimates (x, y) |

    Slot s holds the point of finger s % 3 in the tap at level s // 3.

    ## Reward
    ``reward_success`` +1 for naming the target; ``reward_time`` -0.005 per simulated second;
    ``reward_invalid`` -0.01.

    ## Episode end
    ``terminated`` on a declare action (primitive) or after 600 steps (joint). Registration
    time limit: 200 steps (primitive), 650 (joint).

    ## Info
    At the end: ``is_success``, ``declared``, ``target_index``, ``successful_taps`` (contact
    points recorded on all candidates), ``taps``, ``displacement`` (m, mean horizontal motion
    of the candidates).

    ## Keyword arguments
    Those of the base env (``num_objects`` default 5) and ``localization_noise`` (m).

    ## Version History
    - v0: initial release.
    """

    def __init__(self, num_objects: int = 5, localization_noise: float = 0.01, **kwargs):
        super().__init__(num_objects=num_objects, **kwargs)
        EzPickle.__init__(self, num_objects=num_objects, localization_noise=localization_noise,
                          **kwargs)
        self.localization_noise = check_range("localization_noise", localization_noise, 0.0, 0.05)
        n = self.num_objects
        obs = self.robot_observation_space()
        obs["target_points"] = spaces.Box(-1.0, 1.0, (SLOTS * 3,), np.float32)
        obs["target_mask"] = spaces.Box(0.0, 1.0, (SLOTS,), np.float32)
        obs["candidate_points"] = spaces.Box(-1.0, 1.0, (n * SLOTS * 3,), np.float32)
        obs["candidate_mask"] = spaces.Box(0.0, 1.0, (n * SLOTS,), np.float32)
        obs["candidate_centres"] = spaces.Box(-1.0, 1.0, (2 * n,), np.float32)
        self.observation_space = spaces.Dict(obs)
        if self.control == "primitive":
            self.action_space = spaces.Discrete(n * (MAX_LEVELS + 2))
        else:
            self.action_space = spaces.Box(-1.0, 1.0, (13 + n,), np.float32)

    # -- episode ------------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        self.reset_scene(seed=seed, options=options)
        options = options or {}
        n = self.num_objects
        self.target_index = int(options.get("target_index", self.np_random.integers(n)))
        self.target = self.present_target(self.target_index)
        apply_placements(self._scene, self.data, self.placements)  # the bin poses of reset_scene
        self.controller.hold(SETTLE_SECONDS)
        self.initial_object_positions = self.object_positions()
        noise = self.np_random.normal(0.0, self.localization_noise, (n, 2))
        self.buffers = [TapBuffer(centre=p[:2] + e) for p, e in zip(self.initial_object_positions, noise, strict=True)]
        self.tapper = Tapper(self.controller)
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._area = None
        self._votes = np.zeros(n)
        self._steps = 0
        return self._observation(), {}

    def present_target(self, index: int) -> TapBuffer:
        """Tap the target alone at its known pose (bin centre), the others parked outside."""
        presentation = []
        for k, asset in enumerate(self.objects):
            pose = asset.stable_poses[0]
            if k == index:
                pos = np.array([0.0, 0.0, pose.z + 0.001])
            else:
                pos = np.array([PARK_X, -0.3 + 0.15 * k, pose.z + 0.001])
            presentation.append(Placement(pos, quat_mul(yaw_quat(0.0), pose.quat),
                                                         pose.radius_xy, pose.height))
        apply_placements(self._scene, self.data, presentation)
        self.controller.hold(SETTLE_SECONDS)
        buffer = tap_object_up(Tapper(self.controller), TapBuffer(centre=np.zeros(2)))
        self.controller.move_mount(C.HOME_MOUNT[:3])
        return buffer

    def action_masks(self) -> np.ndarray:
        if self.control != "primitive":
            return np.ones(1, bool)
        n = self.num_objects
        relocalize = np.array([len(b.last_points) > 0 for b in self.buffers])
        return np.concatenate([np.ones(n * MAX_LEVELS, bool), relocalize, np.ones(n, bool)])

    def _observation(self):
        obs = self.robot_observation(self._contact, self._area)
        obs["target_points"] = self.target.points.reshape(-1).astype(np.float32)
        obs["target_mask"] = self.target.mask.astype(np.float32)
        obs["candidate_points"] = np.concatenate([b.points.reshape(-1) for b in self.buffers]).astype(np.float32)
        obs["candidate_mask"] = np.concatenate([b.mask for b in self.buffers]).astype(np.float32)
        obs["candidate_centres"] = np.concatenate([b.centre for b in self.buffers]).astype(np.float32)
        return obs

    # -- stepping -----------------------------------------------------------------------------
    def _task_step(self, action):
        t0 = self.data.time
        n = self.num_objects
        self._steps += 1
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        declared = None
        if self.control == "primitive":
            if action < n * MAX_LEVELS:
                j, level = divmod(action, MAX_LEVELS)
                self.buffers[j].centre = self.tapper.go_to(self.buffers[j].centre, level)
                result = self.tapper.tap()
                self._contact, self._area = result.contact, result.area
                self.buffers[j].record(level, self._contact, result.tips)
            elif action < n * (MAX_LEVELS + 1):
                buffer = self.buffers[action - n * MAX_LEVELS]
                if len(buffer.last_points):
                    buffer.relocalize()
                else:
                    info["reward_invalid"] = -INVALID_COST
            else:
                declared = action - n * (MAX_LEVELS + 1)
        else:
            action = np.clip(np.asarray(action, float), -1, 1)
            self._contact, self._area = self.apply_joint_action(action[:13]), None
            self._votes += action[13:]
            self._record_joint_contacts()
            if self._steps >= JOINT_HORIZON:
                declared = int(np.argmax(self._votes))
        metrics = None if declared is None else self.episode_metrics(declared)
        return self.finish_step(info, t0, metrics)

    def _record_joint_contacts(self) -> None:
        tips = self.hand.tip_positions(self.data)
        centres = np.array([b.centre for b in self.buffers])
        for finger in np.flatnonzero(self._contact):
            j = int(np.argmin(np.linalg.norm(centres - tips[finger, :2], axis=1)))
            level = int(np.clip(round((tips[finger, 2] - TAP_BASE) / TAP_STEP), 0, MAX_LEVELS - 1))
            contact = np.zeros(C.NUM_FINGERS, bool)
            contact[finger] = True
            self.buffers[j].record(level, contact, tips)

    def episode_metrics(self, declared: int) -> dict:
        return {
            "is_success": bool(declared == self.target_index),
            "declared": int(declared),
            "target_index": self.target_index,
            "successful_taps": int(sum(b.successful_taps for b in self.buffers)),
            "taps": int(sum(b.taps for b in self.buffers)),
            "displacement": float(self.object_displacements().mean()),
        }
