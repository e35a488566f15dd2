"""TactoFind/Localize-v0: find the centres of K movable objects by probing a grid."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.base_env import TactoFindEnv
from tactofind_envs.grid import OccupancyMap, ProbeGrid
from tactofind_envs.metrics import kmeans_centres, localization_metrics

LOSS_CAP = 0.25  # m, centre error counted when nothing has been found yet
INVALID_COST = 0.01
JOINT_HORIZON = 400  # env steps of joint control (20 s at 50 ms) before the env answers


class LocalizeEnv(TactoFindEnv):
    """Localize K movable objects in the bin from binary fingertip contacts.

    The paper's localization phase: the bin floor is a grid of ``grid_size`` cells (default
    5 cm); a probe moves the hand above a cell, descends until any fingertip touches or the tips
    reach the table, and lifts. The env keeps the occupancy map; when the episode ends it
    clusters the occupied cells with K-means (K = ``num_objects`` is known, as in the paper) and
    scores the centres against the true centres of mass.

    ## Action space
    ``control="primitive"``: ``Discrete(N + 1)`` with N = cells (81 at 5 cm: a 9 x 9 grid over the bin, 2.5 cm inside the walls).

    | action | meaning |
    |---|---|
    | 0..N-1 | probe cell i (guarded descent at 0.15 m/s that stops on the first fingertip touch or 2 N of vertical load on the mount, lift until the tips are 0.23 m up) |
    | N | done: cluster the map and end the episode |

    Probing a cell twice is a no-op costing ``0.01``; ``action_masks()`` marks valid actions.

    ``control="joint"``: ``Box(-1, 1, (13,))``, setpoint deltas per 50 ms step (frame_skip 20):
    mount x/y/z at most 0.01 m, yaw 0.05 rad, each finger joint 0.1 rad; out-of-range actions
    are clipped. A fingertip contact more than 6 mm above the table marks the cell below the
    tip occupied. The episode ends after 400 steps (20 s) with the env's K-means answer.

    ## Observation space (``Dict`` of flat ``Box``)
    | key | shape | unit | meaning |
    |---|---|---|---|
    | tip_pos | 9 | m | fingertip centres, world frame (forward kinematics) |
    | contact | 3 | 0/1 | binary contact per fingertip (force > 0.02 N), latched over the action |
    | contact_area | 3 | cm^2 | contact-area proxy per fingertip |
    | joints | 13 | m, rad | mount x, y, z, yaw, then nine finger joints |
    | probed | N | 0/1 | cells probed so far |
    | occupied | N | 0/1 | cells where a probe touched an object |
    | contact_height | N | m | height above the table of the first touch in each cell |

    ## Reward
    ``reward_progress``: 10 x decrease of the centre error of the current K-means answer (a
    potential difference, so it telescopes to the final error); ``reward_time``: -0.005 per
    simulated second; ``reward_invalid``: -0.01 for a repeated probe; ``reward_success``: +1 at
    the end when localization succeeds. Each term is in ``info``.

    ## Episode end
    ``terminated`` on the done action (primitive) or after 400 steps (joint); time limit by
    registration (``max_episode_steps``: N + 20 primitive, 450 joint).

    ## Info
    Every step: reward terms, ``probes``, ``sim_time``. At the end: ``is_success`` (every true
    centre matched one-to-one within 7.5 cm), ``center_error`` (m, mean matched distance),
    ``displacement`` (m, mean horizontal object motion), ``predicted_centers``,
    ``true_centers``.

    ## Keyword arguments
    Those of the base env (``num_objects``=3, ``object_split``, ``object_set``, ``friction``,
    ``mass_range``, ``sensor_noise``, ``static_objects``, ``control``, ``render_mode``) and
    ``grid_size`` (m, default 0.05).

    ## Version History
    - v0: initial release.
    """

    def __init__(self, grid_size: float = 0.05, **kwargs):
        super().__init__(**kwargs)
        EzPickle.__init__(self, grid_size=grid_size, **kwargs)
        self.grid = ProbeGrid(grid_size)
        n = self.grid.num_cells
        obs = self.robot_observation_space()
        obs["probed"] = spaces.Box(0.0, 1.0, (n,), np.float32)
        obs["occupied"] = spaces.Box(0.0, 1.0, (n,), np.float32)
        obs["contact_height"] = spaces.Box(0.0, 0.5, (n,), np.float32)
        self.observation_space = spaces.Dict(obs)
        if self.control == "primitive":
            self.action_space = spaces.Discrete(n + 1)
        else:
            self.action_space = self.joint_action_space()

    # -- episode ------------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        self.reset_scene(seed=seed, options=options)
        self.map = OccupancyMap(self.grid)
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._area = None
        self._steps = 0
        self._loss = LOSS_CAP
        return self._observation(), {"probes": 0, "sim_time": 0.0}

    def action_masks(self) -> np.ndarray:
        if self.control != "primitive":
            return np.ones(1, bool)
        return np.append(~self.map.probed, True)

    def _observation(self):
        return {**self.robot_observation(self._contact, self._area), **self.map.observation()}

    def predicted_centres(self) -> np.ndarray:
        return kmeans_centres(self.grid.centres[self.map.occupied], self.num_objects)

    def _centre_loss(self) -> float:
        if not self.map.occupied.any():
            return LOSS_CAP
        errors = localization_metrics(self.predicted_centres(), self.object_positions())
        return min(errors["center_error"], LOSS_CAP)

    def _task_step(self, action):
        t0 = self.data.time
        self._steps += 1
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        done = False
        changed = False
        if self.control == "primitive":
            if action == self.grid.num_cells:
                done = True
            elif self.map.probed[action]:
                info["reward_invalid"] = -INVALID_COST
            else:
                result = self.map.probe(self.controller, action)
                self._contact, self._area = result.contact, result.area
                changed = bool(self.map.occupied[action])
        else:
            self._contact, self._area = self.apply_joint_action(action), None
            changed = self.map.mark_contacts(self._contact, self.hand.tip_positions(self.data))
            done = self._steps >= JOINT_HORIZON
        loss = self._centre_loss() if changed else self._loss
        info["reward_progress"] = 10.0 * (self._loss - loss)
        self._loss = loss
        info["probes"] = int(self.map.probed.sum())
        info["sim_time"] = float(self.data.time)
        return self.finish_step(info, t0, self.episode_metrics() if done else None)

    def episode_metrics(self) -> dict:
        predicted = self.predicted_centres()
        truth = self.object_positions()
        metrics = localization_metrics(predicted, truth)
        metrics["displacement"] = float(self.object_displacements().mean())
        metrics["predicted_centers"] = predicted
        metrics["true_centers"] = truth[:, :2].copy()
        return metrics
