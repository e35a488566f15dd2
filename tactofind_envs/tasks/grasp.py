"""TactoFind/Grasp-v1: lift a localized object by caging it with the three fingers."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.base_env import TactoFindEnv, robot_observation_space
from tactofind_envs.components import GraspCheck
from tactofind_envs.components.candidate_starts import candidate_centers

GRASP_LEVELS = 10  # grasp heights: fingertips 1.5 .. 10.5 cm above the table
SHIFT = 0.01  # m, one shift action moves the center estimate this far
SHIFTS = np.array([(SHIFT, 0.0), (-SHIFT, 0.0), (0.0, SHIFT), (0.0, -SHIFT)])  # +x, -x, +y, -y


class GraspEnv(TactoFindEnv):
    """Grasp and lift object 0 (of ``num_objects``, default 1) from its localized center.

    ## Description
    The paper's grasping phase: a caging grasp around the localized center, then a lift.
    Success: the object's center rises at least 10 cm above its resting height and stays there
    for 1 s.

    ## Action Space
    ``control="primitive"``: ``Discrete(14)``; ``env.unwrapped.action_layout`` names them
    (``grasp(level)``, ``shift(direction)``).

    | action | meaning |
    |---|---|
    | 0..9 | caging grasp at level h: fingers open with the tips 1.5 + h cm above the table, close until each touches, squeeze (+0.12..0.24 rad on J1 until every tip reports >= 0.02 cm^2 of contact area), lift 15 cm at 0.1 m/s, hold 1 s; ends the episode |
    | 10..13 | shift the center estimate by +x, -x, +y, -y 1 cm (the hand moves on the grasp) |

    ``control="joint"``: ``Box(-1, 1, (13,))`` setpoint deltas as in every task (clipped).

    ## Observation Space
    ``Dict`` of flat ``Box``: the robot keys (tip_pos 9 m, contact 3, contact_area 3 cm^2,
    joints 13) and ``center`` (2, m: the current center estimate).

    ## Rewards
    ``reward_progress``: ``progress_weight`` (10) x increase of min(lift, 0.1 m) of the object
    (potential difference); ``reward_success`` ``success_reward`` (1); ``reward_time``
    -``time_cost`` (0.001) per simulated second.

    Joint control adds two potential-based shaping terms (Ng et al. 1999: they leave the best
    policy unchanged), so that a learner finds the object before it can lift it:
    ``reward_reach``: ``reach_weight`` (2) x decrease of the mean distance (m) from the three
    fingertips to the object's center; ``reward_touch``: ``touch_weight`` (0.1) x increase of
    the number of fingertips in contact. Both read ground truth for the reward only; the
    observation stays the robot's.

    ## Starting State
    Object 0 at a random stable pose; the hand 0.45 m above its localized center: the true
    center plus an error vector drawn from the scripted localization's measured errors for the
    scene's object count (``candidate_start="localization"``, the default), or plus Gaussian
    noise whose mean distance is ``candidate_center_noise`` (``"noise"``, the ideal scenario).

    ## Episode End
    ``terminated`` after a grasp action (primitive) or when the object has been held 10 cm up
    for 1 s (joint). ``truncated`` at the time limit: 20 steps (primitive), 300 steps = 15 s
    (joint).

    ## Info
    At the end: ``is_success``, ``lift`` (m, object height gain at the end), ``caged``
    (primitive grasps: all tips touched with enough area), ``surface_tilt`` (primitive grasps,
    deg, ground truth for diagnosis: the steepest upward tilt of the object's surface under a
    tip when the lift began, NaN if no tip touched it; a pinch cannot lift a surface tilted
    past atan(mu)), ``displacement``, ``max_displacement`` (m), ``tipped``.

    ## Arguments
    Those of the base env (``num_objects`` default 1; ``candidate_center_noise``, m),
    ``progress_weight`` (10.0), ``reach_weight`` (2.0) and ``touch_weight`` (0.1).

    ## Version History
    - v0: initial release. Observation key ``centre`` renamed ``center`` (one spelling in
      every public name).
    - v1: ``TactoFind/Grasp-v1``, with every change the v1 entries list since ``-v0``;
      ``-v0`` is retired (``gym.make`` of it raises Gymnasium's ``DeprecatedEnv``, naming
      ``-v1``).
    - v1: scenario "assumed-real" by default (TactoFindEnv, "Scenarios": the paper's protocol
      in our world with our assumptions; first named "paper", still accepted as an alias);
      joint control's reach and touch shaping terms added.
    - v1: info ``surface_tilt`` after a primitive grasp.
    - v1: with several objects (``num_objects`` > 1) a scene's objects are in the order drawn
      from the seed, not the pool's (family-grouped) order.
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

    time_limits = {"primitive": 20, "joint": 300}

    default_num_objects = 1

    def __init__(self, progress_weight: float = 10.0, reach_weight: float = 2.0,
                 touch_weight: float = 0.1, **kwargs):
        super().__init__(**kwargs)
        EzPickle.__init__(self, progress_weight=progress_weight, reach_weight=reach_weight,
                          touch_weight=touch_weight, **kwargs)
        self.progress_weight = float(progress_weight)
        self.reach_weight = float(reach_weight)
        self.touch_weight = float(touch_weight)
        self.check = GraspCheck(observe_center=True)
        self.observation_space = spaces.Dict({**robot_observation_space(), **self.check.space()})
        if self.control == "primitive":
            self.action_layout = ActionLayout([
                ("grasp", {"level": GRASP_LEVELS}), ("shift", {"direction": len(SHIFTS)}),
            ])
            self.action_space = self.action_layout.space()
        else:
            self.action_space = self.joint_action_space()

    def _task_reset(self, options: dict) -> dict:
        truth = self.world.initial_object_positions[:1]
        center = candidate_centers(self.np_random, truth, self.settings.candidate_start,
                                   self.settings.candidate_center_noise,
                                   num_objects=self.num_objects)[0]
        self.check.reset(self.world.initial_object_positions[:, 2], center)
        self.world.hover(center)
        self._contact = np.zeros(C.NUM_FINGERS, bool)
        self._reach, self._touch = self._shaping_potentials()
        return {}

    def _shaping_potentials(self) -> tuple[float, float]:
        """Joint control's shaping potentials: -reach_weight x mean tip distance to the object's
        center, touch_weight x fingertips in contact."""
        tips = self.world.tip_positions()
        distance = float(np.linalg.norm(tips - self.world.object_positions()[0], axis=1).mean())
        return -self.reach_weight * distance, self.touch_weight * float(np.sum(self._contact))

    def _task_observation(self):
        return {**self.robot_observation(self._contact), **self.check.observation()}

    def lift(self) -> float:
        return float(self.check.lifts(self.world)[0])

    def _task_step(self, action):
        info = {"reward_success": 0.0}
        metrics = None
        if self.control == "primitive":
            name, (index,) = self.action_layout.decode(action)
            if name == "grasp":
                result = self.world.grasp(self.check.center, index, self.check.rest_heights)
                self._contact = result.contact
                metrics = {"is_success": bool(result.lifted[0]), "caged": result.caged,
                           "surface_tilt": result.surface_tilt}
            else:
                self.check.shift_center(SHIFTS[index])
        else:
            self._contact = self.world.joint_step(action)
            if self.check.held(self.world, self.world.data.time, only=0) is not None:
                metrics = {"is_success": True}
            reach, touch = self._shaping_potentials()
            info["reward_reach"], info["reward_touch"] = reach - self._reach, touch - self._touch
            self._reach, self._touch = reach, touch
        info["reward_progress"] = self.check.progress(self.world, 0, self.progress_weight)
        if metrics is not None:
            metrics.update(self._lift_metrics())
        return info, metrics

    def _lift_metrics(self) -> dict:
        return {"lift": self.lift()}

    def _end_metrics(self) -> dict:
        return {"is_success": False, **self._lift_metrics()}
