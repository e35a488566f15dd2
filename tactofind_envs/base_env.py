"""The base env: a World, the Gymnasium API around it, time limits, rewards and rendering.

Tasks (tactofind_envs/tasks/) subclass TactoFindEnv: they build their components and their
ActionLayout, and implement ``_task_reset``, ``_task_step``, ``_task_observation`` and
``_end_metrics``. Like Gymnasium's MujocoEnv the env exposes ``model``, ``data``,
``frame_skip`` and ``dt``.
"""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.world.controllers import PhysicsError
from tactofind_envs.object_pool import resolve_object_pool
from tactofind_envs.world import FIDELITIES, make_world
from tactofind_envs.world.scenarios import DEFAULT_SCENARIO
from tactofind_envs.world.settings import (
    MAX_NUM_OBJECTS,
    WorldSettings,
    render_tables,
    scenario_table,
    settings_table,
)

# The keywords that describe the world (WorldSettings' fields other than the scenario).
WORLD_KEYWORDS = tuple(name for name in WorldSettings.keywords() if name != "scenario")

CONTROL_MODES = ("primitive", "joint")


def robot_observation_space() -> dict[str, spaces.Box]:
    """The robot keys of every task: tip_pos (9, m), contact (3), contact_area (3, cm^2),
    joints (13: mount x, y, z in m, yaw and nine finger joints in rad)."""
    low = np.array([C.JOINT_RANGES[n][0] for n in C.ROBOT_JOINTS], np.float32)
    high = np.array([C.JOINT_RANGES[n][1] for n in C.ROBOT_JOINTS], np.float32)
    return {
        "tip_pos": spaces.Box(-1.0, 1.0, (9,), np.float32),
        "contact": spaces.Box(0.0, 1.0, (3,), np.float32),
        "contact_area": spaces.Box(0.0, C.MAX_CONTACT_AREA, (3,), np.float32),
        "joints": spaces.Box(low - 0.2, high + 0.2, (13,), np.float32),
    }


def describe_object_set(object_set) -> str | None:
    """How ``config`` shows the object set: None, a name or path, or a count of assets."""
    if object_set is None or isinstance(object_set, str):
        return object_set
    if isinstance(object_set, os.PathLike):
        return os.fspath(object_set)
    return f"{len(object_set)} assets"


def num_objects_space(settings) -> dict[str, spaces.Box]:
    """The ``num_objects`` observation key (K, given as the paper does), absent when K is hidden."""
    if not settings.known_num_objects:
        return {}
    return {"num_objects": spaces.Box(0.0, float(MAX_NUM_OBJECTS), (1,), np.float32)}


class TactoFindEnv(gym.Env, EzPickle):
    """Base of every TactoFind task; not registered itself (see the tasks' docstrings).

    The world: the D'Claw on its x/y/z/yaw mount over a 0.50 x 0.50 m bin (xml/), K free
    objects attached with MjSpec, dt 2.5 ms. Each reset draws K objects from the pool, puts
    each in one of its stable resting poses with random yaw, clear of the walls and of each
    other, parks the hand 0.45 m up and lets the objects settle for 0.3 s.

    ## Keyword arguments (the same in every task)
    | name | default | meaning |
    |---|---|---|
    | object_set | None | a folder of your meshes, "primitives", or a sequence of assets |
    | control | "primitive" | "primitive" macro actions or "joint" setpoint deltas |
    | render_mode | None | "rgb_array" or "human" |
    | width, height, camera | 480, 480, "bin_view" | rendered frames |
    | time_cost | 0.001 | reward per simulated second, subtracted every step |
    | success_reward | 1.0 | reward when the episode ends in success |
    | fidelity | "physics" | "physics" (MuJoCo dynamics) or "kinematic" (the twin for fast training: primitive control of Localize, Identify, Retrieve; see tactofind_envs.world.kinematic) |

    Every world setting is a keyword too (generated from ``WorldSettings``; docs/world_settings.md).
    A setting left out takes the ``scenario``'s value, else the task's default, else the field's:

    {settings_table}

    ## Scenarios
    What each scenario overrides (blank: the default scenario's value; ``num_objects`` defaults
    to the task's):

    {scenario_table}

    ``ideal`` reproduces the suite's first tables (except that force-guard stops no longer mark
    cells occupied); explicit keywords override a scenario's values. ``assumed-real`` is the
    default of every task (``"paper"`` is accepted as its old name): the paper's protocol in our
    MuJoCo world with our assumptions, not the paper's PyBullet simulation; which setting is the
    paper's and which is ours is in ``tactofind_envs.world.scenarios`` (docs/world_settings.md).

    ``env.unwrapped.config`` is a read-only mapping of every world setting in force.

    ## Rendering
    ``render_mode="rgb_array"`` renders the ``camera`` view. ``metadata["render_fps"]`` is the
    rate of one frame per env step: the control rate 1 / ``dt`` (20 Hz) in joint control, and 2
    in primitive control, where a step is a macro action seconds long (two macro actions a
    second of video). ``tactofind_envs.video.SubstepVideo`` records the frames inside macro
    actions too (``env.unwrapped.substep_callback``); Gymnasium's ``RecordVideo`` works with
    the ``[video]`` extra.

    ## Episode end
    At the end of every episode ``info`` also carries the bin's motion (``displacement``,
    ``max_displacement``, ``tipped``) and the ground truth ``objects`` and ``families`` (names,
    in object order) for per-family tables.

    ``terminated`` when the task ends itself (an answer, a lift). Each control mode has its
    own time limit (``max_episode_steps``, in the task's table); reaching it ends the episode
    with ``truncated=True`` and the task's end-of-episode metrics in ``info`` as they stand.
    Physics errors (a MuJoCo warning or a non-finite state) also truncate, with
    ``info["physics_error"]``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}
    #: frames a second of a video with one frame per env step (Gymnasium's RecordVideo):
    #: the control rate in joint control, two macro actions a second in primitive control
    PRIMITIVE_RENDER_FPS = 2
    max_num_objects = MAX_NUM_OBJECTS
    #: env steps before truncation, per control mode (tasks override)
    time_limits: dict[str, int] = {"primitive": 100, "joint": 400}
    #: whether the kinematic twin can answer this task's macro actions
    supports_kinematic = False

    default_num_objects = 3  # tasks override
    #: the world settings schema: every field is a keyword, validated, and shown in ``config``
    settings_class = WorldSettings

    def __init__(
        self,
        scenario: str = DEFAULT_SCENARIO,
        object_set=None,
        control: str = "primitive",
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: str = "bin_view",
        time_cost: float = 0.001,
        success_reward: float = 1.0,
        fidelity: str = "physics",
        **world_keywords,
    ):
        EzPickle.__init__(
            self, scenario=scenario, object_set=object_set, control=control,
            render_mode=render_mode, width=width, height=height, camera=camera,
            time_cost=time_cost, success_reward=success_reward, fidelity=fidelity,
            **world_keywords,
        )
        known = set(self.settings_class.keywords()) - {"scenario"}
        for name in world_keywords:
            if name not in known:  # Python's own wording, plus what would be valid
                raise TypeError(f"{type(self).__name__}.__init__() got an unexpected keyword "
                                f"argument {name!r}; world keywords are {sorted(known)}")
        if control not in CONTROL_MODES:
            raise ValueError(f"control={control!r} is not one of {CONTROL_MODES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is not one of {self.metadata['render_modes']}")
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity={fidelity!r} is not one of {FIDELITIES}")
        if fidelity == "kinematic" and (control != "primitive" or not self.supports_kinematic):
            raise ValueError(
                f"fidelity='kinematic' serves primitive control of Localize, Identify and Retrieve "
                f"only (got control={control!r} on {type(self).__name__}); use fidelity='physics'"
            )
        if camera not in C.CAMERAS:
            raise ValueError(f"camera={camera!r} is not one of {C.CAMERAS}")
        self.settings = self.settings_class.from_keywords(
            scenario, world_keywords, {"num_objects": self.default_num_objects})
        self.num_objects = self.settings.num_objects
        self.object_pool = resolve_object_pool(self.settings.object_split, object_set)
        self.fidelity = fidelity
        self.world = make_world(fidelity, self.settings, self.object_pool)
        self.world.on_model_change = self._close_renderer
        self.control = control
        fps = round(1.0 / self.dt) if control == "joint" else self.PRIMITIVE_RENDER_FPS
        self.metadata = {**type(self).metadata, "render_fps": fps}
        self.render_mode = render_mode
        self.width, self.height, self.camera = width, height, camera
        self.time_cost = float(time_cost)
        self.success_reward = float(success_reward)
        self.config = self.settings.as_config(object_set=describe_object_set(object_set),
                                              control=control, fidelity=fidelity)
        self.action_layout: ActionLayout | None = None  # tasks set it in primitive control
        self._renderer = None
        self._needs_reset = True
        self._steps = 0

    # -- MujocoEnv-compatible attributes ------------------------------------------------------
    @property
    def model(self):
        return self.world.model

    @property
    def data(self):
        return self.world.data

    @property
    def frame_skip(self) -> int:
        return self.world.frame_skip

    @property
    def dt(self) -> float:
        """Seconds of simulated time per env step in joint control."""
        return self.world.dt

    @property
    def max_episode_steps(self) -> int:
        return self.time_limits[self.control]

    @property
    def substep_callback(self):
        """Called after every physics substep of a macro action when set (video frames)."""
        return self.world.substep_callback

    @substep_callback.setter
    def substep_callback(self, callback) -> None:
        self.world.substep_callback = callback

    # -- Gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        gym.Env.reset(self, seed=seed)
        self.world.reset(self.np_random, options)
        self._steps = 0
        info = self._task_reset(options or {})
        self._needs_reset = False
        return self._task_observation(), info

    def action_masks(self) -> np.ndarray:
        """Valid primitive actions (MaskablePPO); all True in joint control."""
        if self.control != "primitive":
            return np.ones(1, bool)
        return self._task_masks()

    def validate_action(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        if type(action) is int and isinstance(self.action_space, spaces.Discrete):
            return action  # a Python int (not a bool) is its own index: what the checks give
        arr = np.asarray(action)
        if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
            raise ValueError(f"action contains NaN or infinite values: {action!r}")
        if isinstance(self.action_space, spaces.Discrete):
            if arr.size != 1 or not float(arr.reshape(-1)[0]).is_integer():
                raise ValueError(f"action {action!r} is not a valid index of {self.action_space}")
            return int(arr.reshape(-1)[0])
        if arr.shape != self.action_space.shape:
            raise ValueError(f"action shape {arr.shape} != {self.action_space.shape}")
        return arr

    def step(self, action):
        action = self.validate_action(action)
        t0 = self.world.data.time
        self._steps += 1
        try:
            info, end_metrics = self._task_step(action)
        except PhysicsError as error:
            self._needs_reset = True
            info = {"physics_error": str(error), "is_success": False}
            return self._task_observation(), 0.0, False, True, info
        terminated = end_metrics is not None
        truncated = not terminated and self._steps >= self.max_episode_steps
        if truncated:
            end_metrics = self._end_metrics()
        info["reward_time"] = -self.time_cost * (self.world.data.time - t0)
        if end_metrics is not None:
            info.update(end_metrics)
            info.update(self.world.motion_metrics())
            info["objects"] = [a.name for a in self.world.objects]  # ground truth, for tables
            info["families"] = [a.family for a in self.world.objects]
            info["reward_success"] = self.success_reward if info["is_success"] else 0.0
            self._needs_reset = True
        reward = sum(v for k, v in info.items() if k.startswith("reward_"))
        if self.render_mode == "human":
            self.render()
        return self._task_observation(), float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make()")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model, self.data, width=self.width, height=self.height,
                camera_name=self.camera,
            )
        return self._renderer.render(self.render_mode)

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self):
        self._close_renderer()

    # -- shared pieces of the tasks -----------------------------------------------------------
    def robot_observation(self, contact: np.ndarray, area: np.ndarray | None = None) -> dict:
        return self.world.robot_observation(contact, area)

    def num_objects_observation(self) -> dict[str, np.ndarray]:
        if not self.settings.known_num_objects:
            return {}
        return {"num_objects": np.array([self.num_objects], np.float32)}

    def joint_action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (len(C.ROBOT_ACTUATORS),), np.float32)

    # -- task hooks ---------------------------------------------------------------------------
    def _task_reset(self, options: dict) -> dict:
        """Set up the task's components after the world reset; returns the reset info."""
        raise NotImplementedError

    def _task_step(self, action) -> tuple[dict, dict | None]:
        """Run one action; returns (info with reward_* terms, end metrics or None)."""
        raise NotImplementedError

    def _task_observation(self) -> dict:
        raise NotImplementedError

    def _task_masks(self) -> np.ndarray:
        return np.ones(self.action_space.n, bool)

    def _end_metrics(self) -> dict:
        """The end-of-episode metrics as they stand now (used when the time limit ends it)."""
        raise NotImplementedError


TactoFindEnv.__doc__ = render_tables(TactoFindEnv.__doc__, settings_table=settings_table(),
                                     scenario_table=scenario_table())
