"""TactoFind/Identify-v1: name the target among N candidates by tapping them."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.base_env import TactoFindEnv, robot_observation_space
from tactofind_envs.components import TapBuffer, TapMemory
from tactofind_envs.components.tap_memory import tap_object_up
from tactofind_envs.components.candidate_starts import candidate_centers
from tactofind_envs.world.tapping import MAX_LEVELS


def present_target(world, index: int) -> TapBuffer:
    """The paper's target presentation: tap object ``index`` alone at a known pose (bin
    center) with the reference tapping routine, then put the bin back as drawn."""
    world.present_alone(index)
    target = tap_object_up(world, TapBuffer(center=np.zeros(2)))
    world.hover((0.0, 0.0))
    world.restore_placements()
    world.mark_start()
    return target


def identify_layout(num_candidates: int) -> ActionLayout:
    """The primitive action layout for this many candidates: tap, relocalize, declare."""
    n = num_candidates
    return ActionLayout([
        ("tap", {"candidate": n, "level": MAX_LEVELS}),
        ("relocalize", {"candidate": n}),
        ("declare", {"candidate": n}),
    ])


class IdentifyEnv(TactoFindEnv):
    """Identify the target object among ``num_objects`` movable candidates by radial tapping.

    ## Description
    The paper's identification protocol. At reset the hand first taps the target alone at a
    known pose (bin center, its most likely resting pose, yaw 0) with the reference tapping
    routine; that touch sequence is the ``target_*`` observation. Then all candidates (the
    target among them) stand at random poses in the bin, and the agent gets their localized
    centers: with ``candidate_start="localization"`` (the default) the true centers plus error
    vectors drawn from the scripted localization's measured errors for N objects, outliers
    included (``benchmarks/results/localization_errors.md``); with ``"noise"`` (the ideal
    scenario) Gaussian noise whose mean distance is ``candidate_center_noise``.

    ## Action Space
    ``control="primitive"``: ``Discrete(N * 20 + N + N)`` for N candidates;
    ``env.unwrapped.action_layout`` names them (``tap(candidate, level)``,
    ``relocalize(candidate)``, ``declare(candidate)``).

    | action | meaning |
    |---|---|
    | j * 20 + h | tap candidate j at level h: hand on j's center estimate, fingers open with the tips 1.5 + h cm above the table at the lowest point of their sweep, close until each finger touches (2 rad/s), record the fingertip positions, open |
    | 20N + j | relocalize candidate j: center <- 0.5 center + 0.5 mean(last tap's contacts) |
    | 21N + j | declare candidate j the target; ends the episode |

    Relocalizing a candidate whose last tap touched nothing is a no-op costing
    ``invalid_action_cost`` (``action_masks()`` marks it invalid).

    ``control="joint"``: ``Box(-1, 1, (13 + N,))``: the 13 setpoint deltas of every task
    (clipped), then N votes; contacts are recorded for the candidate nearest the fingertip at
    the nearest level; at the time limit the env declares the candidate with the largest
    summed vote.

    ## Observation Space
    ``Dict`` of flat ``Box``: the robot keys of every task (tip_pos 9 m, contact 3,
    contact_area 3 cm^2, joints 13) and:

    | key | shape | unit | meaning |
    |---|---|---|---|
    | target_points | 180 | m | target's contact points, a slot per (level, finger), world frame |
    | target_mask | 60 | 0/1 | which target slots hold a point |
    | candidate_points | N*180 | m | the same for each candidate |
    | candidate_mask | N*60 | 0/1 | |
    | candidate_centers | 2N | m | current center estimates (x, y) |
    | candidate_taps | N*20 | count | taps made on each candidate at each level (what the robot did, touching or not) |

    Slot s holds the point of finger s % 3 in the tap at level s // 3.

    ## Rewards
    ``reward_success`` ``success_reward`` (1) for naming the target; ``reward_time``
    -``time_cost`` (0.001) per simulated second; ``reward_invalid`` -``invalid_action_cost``
    (0.01).

    ## Starting State
    N objects at random stable poses in the bin, the target drawn uniformly (or
    ``options["target_index"]``), its touch sequence recorded; hand 0.45 m above the bin center.

    ## Episode End
    ``terminated`` on a declare action (primitive). ``truncated`` at the time limit: 200 steps
    (primitive; the end metrics then have ``declared`` -1 and no success), 600 steps = 30 s
    (joint; the env then declares the candidate with the largest summed vote).

    ## Info
    At the end: ``is_success``, ``declared``, ``target_index``, ``successful_taps`` (contact
    points recorded on all candidates), ``taps`` and the bin's motion: ``displacement`` (m,
    mean horizontal), ``max_displacement`` (m), ``tipped`` (objects turned over > 30 degrees).

    ## Arguments
    Those of the base env (``num_objects`` default 5; ``candidate_center_noise``, m) and
    ``invalid_action_cost`` (0.01).

    ## Version History
    - v0: initial release. Observation key ``candidate_centres`` renamed
      ``candidate_centers`` (one spelling, ``center``, in every public name); joint control's
      600-step limit now truncates (it terminated before; same answer and metrics).
    - v1: ``TactoFind/Identify-v1``, with every change the v1 entries list since ``-v0``;
      ``-v0`` is retired (``gym.make`` of it raises Gymnasium's ``DeprecatedEnv``, naming
      ``-v1``).
    - v1: scenario "assumed-real" by default (TactoFindEnv, "Scenarios": the paper's protocol
      in our world with our assumptions; first named "paper", still accepted as an alias);
      observation key ``candidate_taps`` added (an agent could not tell an untouched level
      from an untapped one).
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
    - v1: the candidate centers start where the scripted localization leaves them: true
      centers plus error vectors drawn from its measured errors (world setting
      ``candidate_start="localization"``, default); ``"noise"`` keeps the isotropic Gaussian
      start of ``-v0`` (the ideal scenario's).
    """

    supports_kinematic = True
    time_limits = {"primitive": 200, "joint": 600}

    default_num_objects = 5

    def __init__(self, invalid_action_cost: float = 0.01, **kwargs):
        super().__init__(**kwargs)
        EzPickle.__init__(self, invalid_action_cost=invalid_action_cost, **kwargs)
        self.invalid_action_cost = float(invalid_action_cost)
        n = self.num_objects
        self.taps = TapMemory(n)
        self.observation_space = spaces.Dict({**robot_observation_space(), **self.taps.space()})
        if self.control == "primitive":
            self.action_layout = identify_layout(n)
            self.action_space = self.action_layout.space()
        else:
            self.action_space = spaces.Box(-1.0, 1.0, (len(C.ROBOT_ACTUATORS) + n,), np.float32)

    def _task_reset(self, options: dict) -> dict:
        n = self.num_objects
        drawn = int(self.np_random.integers(n))  # drawn even when options name it: one stream
        self.target_index = int(options.get("target_index", drawn))
        target = present_target(self.world, self.target_index)
        centers = candidate_centers(self.np_random, self.world.initial_object_positions,
                                    self.settings.candidate_start,
                                    self.settings.candidate_center_noise)
        self.taps.reset(centers, target)
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._area = None
        self._votes = np.zeros(n)
        return {}

    def _task_masks(self):
        return self.action_layout.mask({"relocalize": self.taps.can_relocalize()})

    def _task_observation(self):
        return {**self.robot_observation(self._contact, self._area), **self.taps.observation()}

    def _task_step(self, action):
        info = {"reward_invalid": 0.0, "reward_success": 0.0}
        declared = None
        if self.control == "primitive":
            name, index = self.action_layout.decode(action)
            buffer = self.taps.buffers[index[0]]
            if name == "tap":
                level = index[1]
                result = self.world.tap(buffer.center, level)
                buffer.center = result.center
                self._contact, self._area = result.contact, result.area
                buffer.record(level, self._contact, result.tips)
            elif name == "relocalize":
                if len(buffer.last_points):
                    buffer.relocalize()
                else:
                    info["reward_invalid"] = -self.invalid_action_cost
            else:
                declared = index[0]
        else:
            action = np.clip(np.asarray(action, float), -1, 1)
            self._contact, self._area = self.world.joint_step(action[:13]), None
            self._votes += action[13:]
            self.taps.record_joint_contacts(self._contact, self.world.tip_positions())
        return info, (None if declared is None else self.identify_metrics(declared))

    def _end_metrics(self) -> dict:
        declared = int(np.argmax(self._votes)) if self.control == "joint" else -1
        return self.identify_metrics(declared)

    def identify_metrics(self, declared: int) -> dict:
        return {
            "is_success": bool(declared == self.target_index),
            "declared": int(declared),
            "target_index": self.target_index,
            **self.taps.metrics(),
        }
