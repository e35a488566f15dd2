"""TactoFind/Localize-v1: find the centers of K movable objects by probing a grid."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.base_env import TactoFindEnv, num_objects_space, robot_observation_space
from tactofind_envs.components import OccupancyMap, ProbeGrid
from tactofind_envs.metrics import localization_metrics, match_centers

LOSS_CAP = 0.25  # m, center error counted when nothing has been found yet


class LocalizeEnv(TactoFindEnv):
    """Localize K movable objects in the bin from binary fingertip contacts.

    ## Description
    The paper's localization phase. The bin floor is a grid of ``grid_size`` cells (default
    5 cm: 9 x 9 = 81 cells, 2.5 cm inside the walls). A probe moves the hand above a cell,
    descends until any fingertip touches or the tips reach the table, and lifts. The env keeps
    the occupancy map; when the episode ends it clusters the occupied cells with K-means
    (K = ``num_objects`` is known, as in the paper; with ``known_num_objects=False`` the done
    action names K) and scores the centers against the true centers of mass. The K-means is
    ``metrics.fast_kmeans_centers`` (numpy; greedy k-means++, 16 starts), for the answer and
    the progress reward alike.

    ## Action Space
    ``control="primitive"``: ``Discrete(N + 1)``, N cells; ``env.unwrapped.action_layout``
    names them (segments ``probe(cell)``, ``done()``).

    | action | meaning |
    |---|---|
    | 0..N-1 | probe cell i: guarded descent (0.15 m/s, capped by the overtravel budget) that stops on the first fingertip touch known, the table, or a guard where set (``force_guard``, ``deflection_guard``), then lift until the tips are 0.23 m up |
    | N | done: cluster the map and end the episode (K unknown: N + k - 1 answers k objects, k = 1..8) |

    Probing a cell twice is a no-op costing ``invalid_action_cost``; ``action_masks()`` marks
    the valid actions.

    ``control="joint"``: ``Box(-1, 1, (13,))``, setpoint deltas per 50 ms step (frame_skip 20):
    mount x/y/z at most 0.01 m, yaw 0.05 rad, each finger joint 0.1 rad; out-of-range actions
    are clipped. A fingertip contact more than 6 mm above the table marks the cell below the
    tip occupied.

    ## Observation Space
    ``Dict`` of flat ``Box``:

    | key | shape | unit | meaning |
    |---|---|---|---|
    | tip_pos | 9 | m | fingertip centers, world frame (forward kinematics) |
    | contact | 3 | 0/1 | binary contact per fingertip (force > 0.02 N), latched over the action |
    | contact_area | 3 | cm^2 | contact-area proxy per fingertip, from the reading that reported its contact (0 without one) |
    | joints | 13 | m, rad | mount x, y, z, yaw, then nine finger joints (``joint_encoder_noise`` on the ten revolute ones) |
    | probed | N | 0/1 | cells probed so far |
    | occupied | N | 0/1 | cells where a probe touched an object |
    | contact_height | N | m | height above the table of the first touch in each cell |
    | num_objects | 1 | count | K (only with ``known_num_objects=True``) |

    ## Rewards
    ``reward_progress``: ``progress_weight`` (10) x decrease of the center error of the current
    K-means answer (capped at 0.25 m; a potential difference, so it telescopes to the final
    error). With K hidden the shaping has no K to cluster with (the true K is not used): its
    loss is the mean distance from each object to the nearest occupied cell until the answer,
    whose center error (with the K it names) is the last potential, so the sum still
    telescopes to the answer's error; ``reward_time``: -``time_cost`` (0.001) per simulated
    second; ``reward_invalid``:
    -``invalid_action_cost`` (0.01) for a repeated probe; ``reward_success``:
    ``success_reward`` (1) at the end when localization succeeds. Each term is in ``info``.

    ## Starting State
    K objects from the pool at random stable poses in the bin (see the base env), hand parked
    0.45 m up with the fingertips together; nothing probed.

    ## Episode End
    ``terminated`` on the done action (primitive). ``truncated`` at the time limit:
    N + 20 steps (primitive), 400 steps = 20 s (joint); the end metrics are then those of the
    K-means answer at that moment.

    ## Info
    Every step: reward terms, ``probes``, ``sim_time``. At the end: ``is_success`` (every true
    center matched one-to-one within 7.5 cm, and as many centers as objects),
    ``success_3cm`` (within 3 cm), ``center_error`` (m, mean matched distance),
    ``estimated_num_objects``, ``predicted_centers``, ``true_centers``, and the bin's motion:
    ``displacement`` (m, mean horizontal), ``max_displacement`` (m), ``tipped`` (objects
    whose up axis turned more than 30 degrees).

    ## Arguments
    Those of the base env (``num_objects`` default 3) and ``grid_size`` (m, default 0.05),
    ``progress_weight`` (10.0), ``invalid_action_cost`` (0.01).

    ## Version History
    - v0: initial release. Joint control's 400-step limit now truncates (it terminated
      before the World refactor; same step count and metrics).
    - v1: ``TactoFind/Localize-v1``, with every change the v1 entries list since ``-v0``;
      ``-v0`` is retired (``gym.make`` of it raises Gymnasium's ``DeprecatedEnv``, naming
      ``-v1``).
    - v1: scenario "assumed-real" by default (TactoFindEnv, "Scenarios": the paper's protocol
      in our world with our assumptions; first named "paper", still accepted as an alias).
    - v1: the answer's and the progress reward's K-means is
      ``metrics.fast_kmeans_centers`` instead of scikit-learn's ``KMeans(n_init=4)`` (~15x
      cheaper a call). On the final maps of development scenes (1,200 of the twin: six table
      rows, seeds 0-199; 12 of physics) success is the same on every scene and the mean
      center error moves by at most 0.04 cm, none of it significant; the progress rewards
      and, on some maps, the centers (now sorted by x, then y) differ from before.
    - v1: a scene's objects are in the order drawn from the seed, not the pool's
      (family-grouped) order, which told an agent where the target's family sat; the same
      seed now places the objects differently.
    - v1: every touch reading is the sensing model's, taken once per camera frame (30 Hz) and
      delivered ``contact_latency`` (30 ms) after it, in both control modes; guarded moves run
      slower (their speeds capped for a frame's wait and the delay) and no longer time out at
      those speeds; the time reward's default ``time_cost`` is 0.001 per simulated second (was
      0.005, which made the scripted method's return negative in Localize-v0 and Retrieve-v0
      at those speeds).
    - v1: free-air fast-forward (world setting ``fast_forward``, default on): in primitive
      control the hand crosses empty air in a closed-form jump instead of stepping every
      substep, agreeing with stepping to about 1e-11 m at each contact; pushes on objects can
      amplify that difference, so an episode may part from the stepped one
      (``fast_forward=False`` steps every substep).
    - v1: each observed contact's ``contact_area`` is that of the reading that reported the
      contact (it was the latest reading's: a false contact, gone a frame later, showed zero
      area); world setting ``joint_encoder_noise`` (4.4e-4 rad by default, 0 in ``ideal``) on
      the ten revolute joints of the ``joints`` observation.
    - v1: with K hidden (``known_num_objects=False``) the progress shaping no longer clusters
      into the true K: its loss is the mean distance from each object to the nearest occupied
      cell, and the answer's center error at the end (the sum telescopes to it).
    """

    supports_kinematic = True

    def __init__(self, grid_size: float = 0.05, progress_weight: float = 10.0,
                 invalid_action_cost: float = 0.01, **kwargs):
        super().__init__(**kwargs)
        EzPickle.__init__(self, grid_size=grid_size, progress_weight=progress_weight,
                          invalid_action_cost=invalid_action_cost, **kwargs)
        self.progress_weight = float(progress_weight)
        self.invalid_action_cost = float(invalid_action_cost)
        self.map = OccupancyMap(ProbeGrid(grid_size))
        n = self.map.grid.num_cells
        self.time_limits = {"primitive": n + 20, "joint": 400}
        self.observation_space = spaces.Dict({
            **robot_observation_space(), **self.map.space(), **num_objects_space(self.settings)})
        if self.control == "primitive":
            done = {} if self.settings.known_num_objects else {"k_minus_1": self.max_num_objects}
            self.action_layout = ActionLayout([("probe", {"cell": n}), ("done", done)])
            self.action_space = self.action_layout.space()
            self._probe_actions = self.action_layout.segment("probe").stop  # 0..N-1 probe
        else:
            self.action_space = self.joint_action_space()

    @property
    def grid(self) -> ProbeGrid:
        return self.map.grid

    def _task_reset(self, options: dict) -> dict:
        self.map.reset()
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._area = None
        self._loss = LOSS_CAP
        self._k_answer = 1
        return {"probes": 0, "sim_time": 0.0}

    def _task_masks(self):
        # action_layout.mask({"probe": ~self.map.probed}), without its generic pass
        mask = np.ones(self.action_layout.size, bool)
        np.logical_not(self.map.probed, out=mask[:self._probe_actions])
        return mask

    def _task_observation(self):
        return {**self.robot_observation(self._contact, self._area), **self.map.observation(),
                **self.num_objects_observation()}

    def predicted_centers(self, k: int | None = None):
        """K-means centers of the map (``metrics.fast_kmeans_centers``): K objects when K is
        known, else the answer's ``k`` (or the estimate of the last answer)."""
        if self.settings.known_num_objects:
            k = self.num_objects
        return self.map.cluster(k if k is not None else self._k_answer, fast=True)

    def _center_loss(self) -> float:
        if not self.map.occupied.any():
            return LOSS_CAP
        truth = self.world.object_positions()
        if self.settings.known_num_objects:
            # localization_metrics' center_error, without the success scores
            errors = match_centers(self.predicted_centers(), truth)
        else:  # no K to cluster with: how far each object is from the nearest occupied cell
            cells = self.grid.centers[self.map.occupied]
            errors = np.linalg.norm(truth[:, None, :2] - cells[None], axis=2).min(axis=1)
        return min(float(errors.mean()), LOSS_CAP)

    def _task_step(self, action):
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        done = changed = False
        if self.control == "primitive":
            if 0 <= action < self._probe_actions:  # probe(cell): the layout's first segment
                name, index = "probe", (action,)
            else:
                name, index = self.action_layout.decode(action)
            if name == "done":
                done = True
                if index:
                    self._k_answer = index[0] + 1
            elif self.map.probed[index[0]]:
                info["reward_invalid"] = -self.invalid_action_cost
            else:
                result = self.world.probe(self.grid.centers[index[0]])
                self._contact, self._area = result.contact, result.area
                changed = self.map.record_probe(index[0], result)
        else:
            self._contact, self._area = self.world.joint_step(action), None
            changed = self.map.mark_contacts(self._contact, self.world.tip_positions())
        end = self._end_metrics() if done else None
        if done and not self.settings.known_num_objects:
            # the answer names K: its error is the last potential (the sum telescopes to it)
            loss = min(float(end["center_error"]), LOSS_CAP)
        else:
            loss = self._center_loss() if changed else self._loss
        info["reward_progress"] = self.progress_weight * (self._loss - loss)
        self._loss = loss
        info["probes"] = int(self.map.probed.sum())
        info["sim_time"] = float(self.world.data.time)
        return info, end

    def _end_metrics(self) -> dict:
        predicted = self.predicted_centers()
        truth = self.world.object_positions()
        metrics = localization_metrics(predicted, truth)
        metrics["estimated_num_objects"] = len(predicted)
        metrics["predicted_centers"] = predicted
        metrics["true_centers"] = truth[:, :2].copy()
        return metrics
