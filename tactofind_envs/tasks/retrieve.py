"""TactoFind/Retrieve-v1: the whole job, from an unknown bin to the target lifted."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.base_env import TactoFindEnv, num_objects_space, robot_observation_space
from tactofind_envs.components import GraspCheck, OccupancyMap, ProbeGrid, TapMemory
from tactofind_envs.components.grasp_check import held_object
from tactofind_envs.metrics import SUCCESS_RADIUS, localization_metrics, matched_objects
from tactofind_envs.world.grasping import SUCCESS_LIFT
from tactofind_envs.world.tapping import MAX_LEVELS
from tactofind_envs.tasks.grasp import GRASP_LEVELS
from tactofind_envs.tasks.identify import present_target

PRIMITIVES = ("probe", "cluster", "tap", "relocalize", "grasp")  # last_primitive's order


class RetrieveEnv(TactoFindEnv):
    """Retrieve the target from a bin of ``num_objects`` (default 3) unknown, movable objects.

    ## Description
    The paper's whole pipeline. The target is tapped first at a known pose (as in
    Identify-v1), then every object stands at a random pose in the bin and nothing about the
    bin is given: the agent probes the grid (Localize-v1's occupancy map), clusters it into K
    candidates, taps them (Identify-v1's tap memory) and grasps one (Grasp-v1's check).
    Success: the target rises 10 cm and is held 1 s, whatever its index among the objects.
    An object lifted together with the target does not undo it (the paper's real-world test
    "deems ... grasping to be successful if the robot is able to lift the chosen object");
    info ``others_lifted`` counts them. Lifting only other objects is a failure.

    ## Action Space
    ``control="primitive"``: ``Discrete(M + 1 + K * 20 + K + K * 10)``, M grid cells (81);
    ``env.unwrapped.action_layout`` names them (``probe(cell)``, ``cluster()``,
    ``tap(candidate, level)``, ``relocalize(candidate)``, ``grasp(candidate, level)``).

    | action | meaning |
    |---|---|
    | 0..M-1 | probe cell i |
    | M | cluster: K-means on the occupancy map gives K candidate centers (again: re-cluster); K unknown: M + k - 1 clusters into k = 1..8 candidates |
    | M+1 + j*20 + h | tap candidate j at level h |
    | M+1+20K + j | relocalize candidate j |
    | M+1+21K + j*10 + g | caging grasp of candidate j at level g, lift and hold; ends |

    Taps, relocalizations and grasps before the first cluster action, repeated probes and
    empty relocalizations are no-ops costing ``invalid_action_cost`` (``action_masks()``).

    ``control="joint"``: ``Box(-1, 1, (13,))`` setpoint deltas (clipped); contacts fill the
    occupancy map, the candidate centers follow its K-means clusters and contacts are recorded
    for the nearest candidate.

    ## Observation Space
    ``Dict`` of flat ``Box``: the robot keys (tip_pos, contact, contact_area, joints), the map
    keys of Localize-v1 (probed, occupied, contact_height), the tap keys of Identify-v1
    (target_points, target_mask, candidate_points, candidate_mask, candidate_centers,
    candidate_taps), ``clustered`` (1), in primitive control ``last_primitive`` (5: one-hot of
    the last action carried out, in the order probe, cluster, tap, relocalize, grasp; zeros
    after reset and after an invalid action; a robot knows its last command, and without it
    "just tapped and touched" and "just relocalized" look alike) and ``num_objects`` (1, only
    with ``known_num_objects=True``). With K unknown there are 8 candidate slots; those past
    the last clustering's k stay empty.

    ## Rewards
    ``reward_success`` ``success_reward`` (1) when the target is retrieved; ``reward_time``
    -``time_cost`` (0.001) per simulated second; ``reward_invalid`` -``invalid_action_cost``
    (0.01).

    ## Starting State
    K objects at random stable poses in the bin, the target's touch sequence recorded (as in
    Identify-v1); nothing probed, no candidates.

    ## Episode End
    ``terminated`` after a grasp action (primitive) or when any object has been held 10 cm up
    for 1 s (joint; a success when the target is among those held). ``truncated`` at the time limit: 400 steps (primitive), 1200 steps = 60 s
    (joint), with ``grasped_index`` -1.

    ## Info
    At the end: ``is_success``, ``localized`` (all centers within 7.5 cm at the last
    clustering), ``success_3cm``, ``center_error`` (m), ``estimated_num_objects``,
    ``identified`` (the grasped candidate is the target: under the best one-to-one matching of
    the candidates' centers to the objects when the grasp began, as localization is scored, the
    candidate the agent chose stands for the target), ``grasped_near_target`` (the grasped candidate's center lay within 7.5 cm of the
    target when the grasp began; ``identified``'s old meaning), ``localized_and_identified``
    (``localized`` and ``identified``; both identification keys False in joint control),
    ``grasped_index`` (the object lifted: the target when it was, else the lowest index
    lifted, -1 if none), ``others_lifted`` (objects other than the target lifted and held with
    it, or instead of it), ``target_index``,
    ``successful_taps``, ``probes``, after a primitive grasp ``surface_tilt`` (deg, as in
    Grasp-v1), and the bin's motion: ``displacement``, ``max_displacement`` (m), ``tipped``.

    ## Arguments
    Those of the base env (``num_objects`` default 3) and ``grid_size`` (m, default 0.05),
    ``invalid_action_cost`` (0.01).

    ## Version History
    - v0: initial release. ``candidate_centres`` renamed ``candidate_centers``; info gains
      ``identified`` and ``localized_and_identified``; joint control's 1200-step limit now
      truncates (it terminated before).
    - v1: ``TactoFind/Retrieve-v1``, with every change the v1 entries list since ``-v0``;
      ``-v0`` is retired (``gym.make`` of it raises Gymnasium's ``DeprecatedEnv``, naming
      ``-v1``).
    - v1: scenario "assumed-real" by default (TactoFindEnv, "Scenarios": the paper's protocol
      in our world with our assumptions; first named "paper", still accepted as an alias);
      observation key ``candidate_taps`` (Identify's) added; then ``last_primitive``
      (a memoryless agent could not tell whether its last tap or a relocalization came last);
      then info ``surface_tilt`` after a primitive grasp.
    - v1: a scene's objects are in the order drawn from the seed, not the pool's
      (family-grouped) order, which told an agent where the target's family sat; the same
      seed now places the objects differently.
    - v1: info ``identified`` means the chosen candidate is the target (by the
      candidates' one-to-one matching to the objects), no longer that its center lay within
      7.5 cm of the target: two candidates can both lie that close to it, and only one stands
      for it. The distance test is kept as ``grasped_near_target``.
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
    - v1: success is the target lifted and held, whatever its index (it was the lowest index
      lifted, so the target lifted together with a lower-indexed neighbour failed); objects
      lifted with the target do not undo it (info ``others_lifted`` counts them); joint
      control holds each object's lift on its own timer.
    """

    supports_kinematic = True
    time_limits = {"primitive": 400, "joint": 1200}

    default_num_objects = 3

    def __init__(self, grid_size: float = 0.05, invalid_action_cost: float = 0.01, **kwargs):
        super().__init__(**kwargs)
        EzPickle.__init__(self, grid_size=grid_size, invalid_action_cost=invalid_action_cost,
                          **kwargs)
        self.invalid_action_cost = float(invalid_action_cost)
        known = self.settings.known_num_objects
        # candidate slots: K when K is known, else as many as a bin can hold
        k = self.num_objects if known else self.max_num_objects
        self.map = OccupancyMap(ProbeGrid(grid_size))
        self.taps = TapMemory(k)
        self.check = GraspCheck()
        last = ({"last_primitive": spaces.Box(0.0, 1.0, (len(PRIMITIVES),), np.float32)}
                if self.control == "primitive" else {})
        self.observation_space = spaces.Dict({
            **robot_observation_space(), **self.map.space(), **self.taps.space(),
            "clustered": spaces.Box(0.0, 1.0, (1,), np.float32), **last,
            **num_objects_space(self.settings),
        })
        if self.control == "primitive":
            self.action_layout = ActionLayout([  # segments named as in PRIMITIVES
                ("probe", {"cell": self.map.grid.num_cells}),
                ("cluster", {} if known else {"k_minus_1": k}),
                ("tap", {"candidate": k, "level": MAX_LEVELS}),
                ("relocalize", {"candidate": k}),
                ("grasp", {"candidate": k, "level": GRASP_LEVELS}),
            ])
            self.action_space = self.action_layout.space()
        else:
            self.action_space = self.joint_action_space()

    @property
    def grid(self) -> ProbeGrid:
        return self.map.grid

    def _task_reset(self, options: dict) -> dict:
        drawn = int(self.np_random.integers(self.num_objects))  # drawn even when options name it
        self.target_index = int(options.get("target_index", drawn))
        target = present_target(self.world, self.target_index)
        self.map.reset()
        self.taps.reset(np.zeros((self.taps.num_candidates, 2)), target)
        self.num_candidates = 0  # candidates of the last clustering
        self.check.reset(self.world.initial_object_positions[:, 2])
        self.clustered = False
        self.cluster_metrics = {"center_error": float("nan"), "localized": False,
                                "success_3cm": False, "estimated_num_objects": 0}
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._area = None
        self.last_primitive = None
        return {}

    def _task_masks(self):
        live = np.arange(self.taps.num_candidates) < self.num_candidates  # False until clustered
        return self.action_layout.mask({
            "probe": ~self.map.probed, "tap": live[:, None], "grasp": live[:, None],
            "relocalize": live & self.taps.can_relocalize(),
        })

    def _task_observation(self):
        obs = {
            **self.robot_observation(self._contact, self._area), **self.map.observation(),
            **self.taps.observation(), "clustered": np.array([float(self.clustered)], np.float32),
            **self.num_objects_observation(),
        }
        if self.control == "primitive":
            obs["last_primitive"] = np.array([name == self.last_primitive for name in PRIMITIVES],
                                             np.float32)
        return obs

    def _cluster(self, k: int) -> None:
        centers = self.map.cluster(k)
        slots = np.zeros((self.taps.num_candidates, 2))
        slots[:k] = centers
        self.taps.reset(slots)
        self.num_candidates = k
        self.clustered = True
        metrics = localization_metrics(centers, self.world.object_positions())
        self.cluster_metrics = {"center_error": metrics["center_error"],
                                "localized": metrics["is_success"],
                                "success_3cm": metrics["success_3cm"],
                                "estimated_num_objects": k}

    def _task_step(self, action):
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        if self.control == "joint":
            return info, self._joint_step(action)
        if not self.action_masks()[action]:
            info["reward_invalid"] = -self.invalid_action_cost
            self.last_primitive = None
            return info, None
        name, index = self.action_layout.decode(action)
        self.last_primitive = name
        if name == "probe":
            result = self.world.probe(self.grid.centers[index[0]])
            self._contact, self._area = result.contact, result.area
            self.map.record_probe(index[0], result)
        elif name == "cluster":
            self._cluster(index[0] + 1 if index else self.num_objects)
        elif name == "tap":
            buffer, level = self.taps.buffers[index[0]], index[1]
            result = self.world.tap(buffer.center, level)
            buffer.center = result.center
            self._contact, self._area = result.contact, result.area
            buffer.record(level, self._contact, result.tips)
        elif name == "relocalize":
            self.taps.buffers[index[0]].relocalize()
        else:
            return info, self._grasp(*index)
        return info, None

    def _grasp(self, j: int, level: int) -> dict:
        center = self.taps.buffers[j].center
        # Ground truth for info only, as the grasp begins: the object each live candidate
        # stands for (the best one-to-one matching of candidate centers to objects, as
        # localization is scored), and how far the chosen candidate is from the target.
        truth = self.world.object_positions()
        centers = np.array([b.center for b in self.taps.buffers[:self.num_candidates]])
        identified = bool(matched_objects(centers, truth)[j] == self.target_index)
        near = bool(np.linalg.norm(center - truth[self.target_index, :2]) <= SUCCESS_RADIUS)
        result = self.world.grasp(center, level)
        self._contact, self._area = result.contact, None  # the hold's readings
        return {**self.retrieve_metrics(result.lifted, identified, near),
                "surface_tilt": result.surface_tilt}

    def _joint_step(self, action) -> dict | None:
        self._contact, self._area = self.world.joint_step(action), None
        if self.map.mark_contacts(self._contact, self.world.tip_positions()):
            # the candidates follow the map: centers from K-means, their points are kept
            self.taps.move_centers(self.map.cluster(self.taps.num_candidates))
            self.num_candidates = self.taps.num_candidates
            self.clustered = True
        if self.clustered:
            self.taps.record_joint_contacts(self._contact, self.world.tip_positions())
        held = self.check.held(self.world, self.world.data.time, prefer=self.target_index)
        if held is None:
            return None
        lifted = self.check.lifts(self.world) >= SUCCESS_LIFT
        lifted[held] = True
        return self.retrieve_metrics(lifted, False, False)

    def _end_metrics(self) -> dict:
        return self.retrieve_metrics(np.zeros(self.num_objects, bool), False, False)

    def retrieve_metrics(self, lifted: np.ndarray, identified: bool, near: bool) -> dict:
        """The end-of-episode info from the objects ``lifted`` and held (K,): a success when
        the target is among them; ``identified``: the chosen candidate is the target,
        ``near``: its center lay within 7.5 cm of the target (both False without a grasp
        action: joint control, the time limit)."""
        grasped = held_object(lifted, self.target_index)
        others = int(np.count_nonzero(lifted)) - int(bool(lifted[self.target_index]))
        return {
            "is_success": grasped == self.target_index,
            "grasped_index": -1 if grasped is None else grasped,
            "others_lifted": others,
            "target_index": self.target_index,
            **self.cluster_metrics,
            "identified": identified,
            "grasped_near_target": near,
            "localized_and_identified": bool(self.cluster_metrics["localized"] and identified),
            "successful_taps": self.taps.metrics()["successful_taps"],
            "probes": int(self.map.probed.sum()),
        }
