"""TactoFind/Retrieve-v0: the whole job, from an unknown bin to the target lifted."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs.grasping import SUCCESS_LIFT, HoldTimer, cage_and_lift, hold_lifted
from tactofind_envs.grid import OccupancyMap, ProbeGrid
from tactofind_envs.metrics import kmeans_centres, localization_metrics
from tactofind_envs.tapping import MAX_LEVELS, TapBuffer
from tactofind_envs.tasks.grasp import GRASP_LEVELS
from tactofind_envs.tasks.identify import INVALID_COST, IdentifyEnv

JOINT_HORIZON = 1200  # 60 s at 50 ms


class RetrieveEnv(IdentifyEnv):
    """Retrieve the target from a bin of ``num_objects`` (default 3) unknown, movable objects.

    Reset as in Identify-v0 (the target is tapped first at a known pose, then every object is
    placed at a random pose in the bin), but nothing about the bin is given: the agent probes
    the grid (Localize-v0), clusters the occupancy map into K candidates, taps them
    (Identify-v0) and grasps one (Grasp-v0). Success: the target rises 10 cm and is held 1 s.

    ## Action space
    ``control="primitive"``: ``Discrete(M + 1 + K * 20 + K + K * 10)``, M grid cells (81).

    | action | meaning |
    |---|---|
    | 0..M-1 | probe cell i |
    | M | cluster: K-means on the occupancy map gives K candidate centres (again: re-cluster) |
    | M+1 + j*20 + h | tap candidate j at level h |
    | M+1+20K + j | relocalize candidate j |
    | M+1+21K + j*10 + g | caging grasp of candidate j at level g, lift and hold; ends |

    Taps, relocalizations and grasps before the first cluster action, repeated probes and
    empty relocalizations are no-ops costing 0.01 (``action_masks()``).

    ``control="joint"``: ``Box(-1, 1, (13,))`` setpoint deltas (clipped); contacts fill the
    occupancy map, the candidate centres follow its K-means clusters and contacts are recorded
    for the nearest candidate; the episode ends when any object is held 10 cm up for 1 s, or after 1200
    steps (60 s).

    ## Observation space (``Dict`` of flat ``Box``)
    Robot keys (tip_pos, contact, contact_area, joints), the map keys of Localize-v0
    (probed, occupied, contact_height), the tap keys of Identify-v0 (target_points,
    target_mask, candidate_points, candidate_mask, candidate_centres) and ``clustered`` (1).

    ## Reward
    ``reward_success`` +1 when the target is retrieved; ``reward_time`` -0.005 per simulated
    second; ``reward_invalid`` -0.01.

    ## Info
    At the end: ``is_success``, ``localized`` (all centres within 7.5 cm at the last
    clustering), ``center_error`` (m), ``grasped_index`` (true object lifted, -1 if none),
    ``target_index``, ``successful_taps``, ``probes``, ``displacement`` (m).

    ## Version History
    - v0: initial release.
    """

    def __init__(self, num_objects: int = 3, grid_size: float = 0.05, **kwargs):
        super().__init__(num_objects=num_objects, **kwargs)
        EzPickle.__init__(self, num_objects=num_objects, grid_size=grid_size, **kwargs)
        self.grid = ProbeGrid(grid_size)
        m = self.grid.num_cells
        obs = dict(self.observation_space.spaces)
        obs["probed"] = spaces.Box(0.0, 1.0, (m,), np.float32)
        obs["occupied"] = spaces.Box(0.0, 1.0, (m,), np.float32)
        obs["contact_height"] = spaces.Box(0.0, 0.5, (m,), np.float32)
        obs["clustered"] = spaces.Box(0.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Dict(obs)
        k = self.num_objects
        self._offsets = np.cumsum([0, m, 1, k * MAX_LEVELS, k, k * GRASP_LEVELS])
        if self.control == "primitive":
            self.action_space = spaces.Discrete(int(self._offsets[-1]))
        else:
            self.action_space = self.joint_action_space()

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        self.map = OccupancyMap(self.grid)
        self.buffers = [TapBuffer(centre=np.zeros(2)) for _ in range(self.num_objects)]
        self.clustered = False
        self._hold = HoldTimer()
        self.cluster_metrics = {"center_error": float("nan"), "localized": False}
        return self._observation(), info

    def action_masks(self) -> np.ndarray:
        if self.control != "primitive":
            return np.ones(1, bool)
        k = self.num_objects
        clustered = np.full(k * MAX_LEVELS, self.clustered)
        relocalize = np.array([self.clustered and len(b.last_points) > 0 for b in self.buffers])
        return np.concatenate([~self.map.probed, [True], clustered, relocalize,
                               np.full(k * GRASP_LEVELS, self.clustered)])

    def _observation(self):
        obs = super()._observation()
        if hasattr(self, "map"):
            obs.update(self.map.observation())
            obs["clustered"] = np.array([float(self.clustered)], np.float32)
        else:  # during IdentifyEnv.reset, before the map exists
            m = self.grid.num_cells
            obs.update(probed=np.zeros(m, np.float32), occupied=np.zeros(m, np.float32),
                       contact_height=np.zeros(m, np.float32), clustered=np.zeros(1, np.float32))
        return obs

    def _cluster(self) -> None:
        centres = kmeans_centres(self.grid.centres[self.map.occupied], self.num_objects)
        self.buffers = [TapBuffer(centre=c.copy()) for c in centres]
        self.clustered = True
        metrics = localization_metrics(centres, self.object_positions())
        self.cluster_metrics = {"center_error": metrics["center_error"],
                                "localized": metrics["is_success"]}

    def _grasp(self, j: int, level: int) -> int:
        """Grasp candidate j; returns the index of the object held 10 cm up for 1 s, or -1."""
        rest = self.object_positions()[:, 2].copy()
        cage_and_lift(self.tapper, self.buffers[j].centre, level)
        lifted = hold_lifted(self.controller, lambda: self.object_positions()[:, 2], rest)
        return int(np.flatnonzero(lifted)[0]) if lifted.any() else -1

    def _task_step(self, action):
        t0 = self.data.time
        self._steps += 1
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        grasped = None
        if self.control == "primitive":
            probe, cluster, tap, reloc, grasp, _ = self._offsets
            valid = bool(self.action_masks()[action])
            if not valid:
                info["reward_invalid"] = -INVALID_COST
            elif action < cluster:
                result = self.map.probe(self.controller, action)
                self._contact, self._area = result.contact, result.area
                self.tapper.level = None
            elif action < tap:
                self._cluster()
            elif action < reloc:
                j, level = divmod(action - tap, MAX_LEVELS)
                self.buffers[j].centre = self.tapper.go_to(self.buffers[j].centre, level)
                result = self.tapper.tap()
                self._contact, self._area = result.contact, result.area
                self.buffers[j].record(level, self._contact, result.tips)
            elif action < grasp:
                self.buffers[action - reloc].relocalize()
            else:
                j, level = divmod(action - grasp, GRASP_LEVELS)
                grasped = self._grasp(j, level)
        else:
            self._contact, self._area = self.apply_joint_action(action), None
            if self.map.mark_contacts(self._contact, self.hand.tip_positions(self.data)):
                # the candidates follow the map: centres from K-means, their points are kept
                centres = kmeans_centres(self.grid.centres[self.map.occupied], self.num_objects)
                for buffer, centre in zip(self.buffers, centres, strict=True):
                    buffer.centre = centre.copy()
                self.clustered = True
            if self.clustered:
                self._record_joint_contacts()
            grasped = self._joint_hold_check()
        metrics = None if grasped is None else self.retrieve_metrics(grasped)
        return self.finish_step(info, t0, metrics)

    def _joint_hold_check(self):
        lifted = self.object_positions()[:, 2] - self.initial_object_positions[:, 2] >= SUCCESS_LIFT
        if self._hold.update(bool(lifted.any()), self.data.time):
            return int(np.flatnonzero(lifted)[0])
        return -1 if self._steps >= JOINT_HORIZON else None

    def retrieve_metrics(self, grasped: int) -> dict:
        return {
            "is_success": bool(grasped == self.target_index),
            "grasped_index": int(grasped),
            "target_index": self.target_index,
            **self.cluster_metrics,
            "successful_taps": int(sum(b.successful_taps for b in self.buffers)),
            "probes": int(self.map.probed.sum()),
            "displacement": float(self.object_displacements().mean()),
        }
