"""The base env: model and data, seeding, scene randomisation, robot observations, rendering.

Tasks (tactofind_envs/tasks/) subclass TactoFindEnv and add their spaces, macro actions and
metrics. Like Gymnasium's MujocoEnv it exposes ``model``, ``data``, ``frame_skip`` and ``dt``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from tactofind_envs import constants as C
from tactofind_envs import scene
from tactofind_envs.controllers import Controller, PhysicsError
from tactofind_envs.hand import Hand
from tactofind_envs.object_pool import resolve_object_pool

CONTROL_MODES = ("primitive", "joint")
SETTLE_SECONDS = 0.3  # objects settle this long after placement, before the episode starts
TIME_COST = 0.005  # reward per simulated second, in every task
NOISE_MARGIN_SIGMAS = 4.0  # a noisy detector's threshold sits this many sigmas higher
PLACEMENT_REDRAWS = 20  # draws of a new object set when one does not fit in the bin
# Joint control: largest change of each setpoint per env step (action 1.0).
JOINT_DELTA = np.array([0.01, 0.01, 0.01, 0.05] + [0.1] * 9)


def check_range(name: str, value, low: float, high: float | None = None) -> float:
    """``value`` as a float, or a ValueError naming the parameter and its valid range."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    upper = math.inf if high is None else high
    if not (low <= value <= upper) or math.isnan(value):
        raise ValueError(f"{name}={value} is out of range; valid: {low} <= {name} <= {upper}")
    return value


class TactoFindEnv(gym.Env, EzPickle):
    """Base of every TactoFind task; not registered itself (see the tasks' docstrings).

    The world: the D'Claw on its x/y/z/yaw mount over a 0.50 x 0.50 m bin (xml/), K free
    objects attached with MjSpec, dt 2.5 ms. Each reset draws K objects from the pool, puts
    each in one of its stable resting poses with random yaw, clear of the walls and of each
    other, parks the hand 0.45 m up and lets the objects settle for 0.3 s.

    ## Keyword arguments (the same in every task)
    | name | default | meaning |
    |---|---|---|
    | num_objects | task's | objects in the bin (1..8; a ValueError when they cannot fit) |
    | object_split | "train" | "train", "val" or "test" of the committed set (val/test: novel) |
    | object_set | None | a folder of your meshes, "primitives", or a sequence of assets |
    | friction | 0.5 | sliding friction of objects, table and bin (0 < mu <= 5); fingertips are silicone gel at 1.0 and MuJoCo takes the larger of a pair |
    | mass_range | None | (low, high) kg: each object's mass drawn uniformly per episode (inertia scaled with it); None keeps the set's masses |
    | sensor_noise | 0.0 | sigma (N) of Gaussian noise on the touch force; detection then needs 0.02 N + 4 sigma |
    | static_objects | False | objects fixed in place (the paper's static-object ablation) |
    | control | "primitive" | "primitive" macro actions or "joint" setpoint deltas |
    | render_mode | None | "rgb_array" or "human" |
    | frame_skip | 20 | physics substeps per joint-control step (50 ms) |

    Physics errors (a MuJoCo warning or a non-finite state) end the episode with
    ``truncated=True`` and ``info["physics_error"]``. Friction and mass are edited in the
    model per episode; the model is recompiled only when the set of objects changes (cached).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}
    max_num_objects = 8

    def __init__(
        self,
        num_objects: int = 3,
        object_split: str = "train",
        object_set=None,
        friction: float = 0.5,
        mass_range: tuple[float, float] | None = None,
        sensor_noise: float = 0.0,
        static_objects: bool = False,
        control: str = "primitive",
        render_mode: str | None = None,
        frame_skip: int = 20,
        width: int = 480,
        height: int = 480,
        camera: str = "bin_view",
    ):
        EzPickle.__init__(
            self, num_objects=num_objects, object_split=object_split, object_set=object_set,
            friction=friction, mass_range=mass_range, sensor_noise=sensor_noise,
            static_objects=static_objects, control=control, render_mode=render_mode,
            frame_skip=frame_skip, width=width, height=height, camera=camera,
        )
        if control not in CONTROL_MODES:
            raise ValueError(f"control={control!r} is not one of {CONTROL_MODES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is not one of {self.metadata['render_modes']}")
        if not isinstance(num_objects, (int, np.integer)) or not 1 <= num_objects <= self.max_num_objects:
            raise ValueError(f"num_objects={num_objects!r}; valid: an integer 1..{self.max_num_objects}")
        self.friction = check_range("friction", friction, 0.0, 5.0)
        if self.friction <= 0:
            raise ValueError(f"friction={friction} must be positive (valid: 0 < friction <= 5)")
        if mass_range is not None:
            if len(mass_range) != 2:
                raise ValueError(f"mass_range={mass_range!r}; valid: (low, high) in kg")
            low = check_range("mass_range[0]", mass_range[0], 0.0)
            high = check_range("mass_range[1]", mass_range[1], low)
            if low <= 0:
                raise ValueError(f"mass_range={mass_range!r}: masses must be positive kg (0 < low <= high)")
            mass_range = (low, high)
        self.mass_range = mass_range
        self.sensor_noise = check_range("sensor_noise", sensor_noise, 0.0, 10.0)
        if not isinstance(frame_skip, (int, np.integer)) or not 1 <= frame_skip <= C.TOUCH_HISTORY:
            raise ValueError(f"frame_skip={frame_skip!r}; valid: an integer 1..{C.TOUCH_HISTORY}")
        self.num_objects = int(num_objects)
        self.object_split = object_split
        self.object_pool = resolve_object_pool(object_split, object_set)
        if len(self.object_pool) < self.num_objects:
            raise ValueError(
                f"num_objects={num_objects} exceeds the {len(self.object_pool)} objects available"
            )
        scene.check_fits(self.object_pool, self.num_objects)
        self.static_objects = bool(static_objects)
        self.control = control
        self.render_mode = render_mode
        self.frame_skip = int(frame_skip)
        self.width, self.height, self.camera = width, height, camera

        self._scene_assets: tuple | None = None
        # Called after every physics substep of a macro action when set (video frame capture).
        self.substep_callback = None
        self._renderer = None
        self._needs_reset = True
        self._load_scene(self.object_pool[: self.num_objects])
        if camera not in C.CAMERAS:
            raise ValueError(f"camera={camera!r} is not one of {C.CAMERAS}")

    # -- scene ------------------------------------------------------------------------------
    def _load_scene(self, assets: tuple) -> None:
        """Switch to a compiled scene with these objects (compiled once, then cached)."""
        if assets == self._scene_assets:
            return
        self._scene = scene.compile_scene(assets, static=self.static_objects)
        self.model = self._scene.model
        self.data = mujoco.MjData(self.model)
        self.hand = Hand(self.model)
        self.objects = list(assets)
        self._scene_assets = assets
        bodies = [o.body for o in self._scene.objects]
        self._base_mass = self.model.body_mass[bodies].copy()
        self._base_inertia = self.model.body_inertia[bodies].copy()
        self._world_geoms = np.array(
            [self.model.geom(n).id for n in (C.TABLE_GEOM, *C.BIN_WALL_GEOMS)]
        )
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    @property
    def dt(self) -> float:
        """Seconds of simulated time per env step in joint control."""
        return self.model.opt.timestep * self.frame_skip

    def _randomise_physics(self) -> None:
        model = self.model
        object_geoms = np.concatenate([o.geoms for o in self._scene.objects])
        model.geom_friction[object_geoms, 0] = self.friction
        model.geom_friction[self._world_geoms, 0] = self.friction
        if self.mass_range is not None:
            bodies = [o.body for o in self._scene.objects]
            masses = self.np_random.uniform(*self.mass_range, size=len(bodies))
            scale = masses / self._base_mass
            model.body_mass[bodies] = masses
            model.body_inertia[bodies] = self._base_inertia * scale[:, None]

    def read_contacts(self, data: mujoco.MjData) -> np.ndarray:
        """Binary contact per fingertip, read every physics substep.

        Exact sensing: touch force above CONTACT_THRESHOLD_N (0.02 N). With ``sensor_noise``
        = sigma > 0 (the paper's "noisy contact" ablation) the force carries Gaussian noise of
        sigma newtons (from the env's generator) and the detector must clear the threshold by
        4 sigma to keep false alarms rare (3e-5 per substep), so light touches are missed and
        contact is detected late, at a higher force.
        """
        return self.classify_forces(data.sensordata[self.hand.touch_slice])

    def classify_forces(self, force: np.ndarray) -> np.ndarray:
        """Binary contact from touch forces (any shape), with the noise model above."""
        if self.sensor_noise > 0:
            noisy = force + self.np_random.normal(0.0, self.sensor_noise, force.shape)
            return noisy > C.CONTACT_THRESHOLD_N + NOISE_MARGIN_SIGMAS * self.sensor_noise
        return force > C.CONTACT_THRESHOLD_N

    def reset_scene(self, *, seed: int | None = None, options: dict | None = None) -> None:
        """Draw objects and poses, place them, park the hand and let the objects settle."""
        gym.Env.reset(self, seed=seed)
        options = options or {}
        names = options.get("objects")
        if names is not None:
            by_name = {a.name: a for a in self.object_pool}
            missing = [n for n in names if n not in by_name]
            if missing or len(names) != self.num_objects:
                raise ValueError(
                    f"options['objects']={names!r}: need {self.num_objects} names from the pool"
                    + (f"; unknown: {missing}" if missing else "")
                )
            assets = tuple(by_name[n] for n in names)
        else:
            picks = self.np_random.choice(len(self.object_pool), self.num_objects, replace=False)
            assets = tuple(self.object_pool[i] for i in sorted(picks))
        for attempt in range(PLACEMENT_REDRAWS):
            try:
                placements = scene.sample_placements(self.np_random, assets)
                break
            except ValueError:
                if names is not None or attempt == PLACEMENT_REDRAWS - 1:
                    raise
                picks = self.np_random.choice(len(self.object_pool), self.num_objects, replace=False)
                assets = tuple(self.object_pool[i] for i in sorted(picks))
        self._load_scene(assets)
        mujoco.mj_resetData(self.model, self.data)
        self._randomise_physics()
        self.placements = placements
        scene.apply_placements(self._scene, self.data, self.placements)
        self.hand.set_home(self.data)
        mujoco.mj_forward(self.model, self.data)
        self.controller = Controller(
            self.model, self.data, self.hand, self.read_contacts, self.substep_callback
        )
        self.controller.hold(SETTLE_SECONDS)
        self.initial_object_positions = scene.object_positions(self._scene, self.data)
        self._needs_reset = False

    # -- ground truth, for info and metrics only (never in observations) ----------------------
    def object_positions(self) -> np.ndarray:
        return scene.object_positions(self._scene, self.data)

    def object_displacements(self) -> np.ndarray:
        """(K,) horizontal distance each object moved since the episode began, m."""
        delta = self.object_positions() - self.initial_object_positions
        return np.linalg.norm(delta[:, :2], axis=1)

    # -- robot observation ------------------------------------------------------------------
    @staticmethod
    def robot_observation_space() -> dict[str, spaces.Box]:
        low = np.array([C.JOINT_RANGES[n][0] for n in C.ROBOT_JOINTS], np.float32)
        high = np.array([C.JOINT_RANGES[n][1] for n in C.ROBOT_JOINTS], np.float32)
        return {
            "tip_pos": spaces.Box(-1.0, 1.0, (9,), np.float32),
            "contact": spaces.Box(0.0, 1.0, (3,), np.float32),
            "contact_area": spaces.Box(0.0, 50.0, (3,), np.float32),
            "joints": spaces.Box(low - 0.2, high + 0.2, (13,), np.float32),
        }

    def robot_observation(self, contact: np.ndarray, area: np.ndarray | None = None):
        """Robot keys; ``contact`` (and ``area``, default: now) as the last action sensed them."""
        area = self.hand.contact_area(self.data) if area is None else area
        data, hand = self.data, self.hand
        return {
            "tip_pos": data.site_xpos[hand.tip_sites].astype(np.float32).reshape(-1),
            "contact": contact.astype(np.float32),
            "contact_area": np.minimum(area, 50.0).astype(np.float32),
            "joints": data.qpos[hand.qpos_slice].astype(np.float32),
        }

    # -- joint control ----------------------------------------------------------------------
    def joint_action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (len(C.ROBOT_ACTUATORS),), np.float32)

    def apply_joint_action(self, action: np.ndarray) -> np.ndarray:
        """Move every setpoint by action * JOINT_DELTA (action clipped to [-1, 1]) and run
        frame_skip substeps in one ``mj_step``; returns the contacts latched over every one of
        those substeps, read back from the touch sensors' history buffers."""
        action = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        ctl = self.controller
        low, high = self.hand.ctrl_low, self.hand.ctrl_high
        ctl.mount_setpoint = np.clip(
            ctl.mount_setpoint + action[:4] * JOINT_DELTA[:4], low[:4], high[:4]
        )
        ctl.finger_setpoint = np.clip(
            ctl.finger_setpoint + action[4:] * JOINT_DELTA[4:], low[4:], high[4:]
        )
        ctl._apply()
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        ctl.substeps += self.frame_skip
        ctl.check_physics()
        forces = self.hand.touch_history(self.data, self.frame_skip)
        return self.classify_forces(forces).any(axis=1)

    # -- gymnasium API ----------------------------------------------------------------------
    def validate_action(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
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
        try:
            obs, reward, terminated, info = self._task_step(action)
            truncated = False
        except PhysicsError as error:
            self._needs_reset = True
            obs, reward, terminated, truncated = self._observation(), 0.0, False, True
            info = {"physics_error": str(error), "is_success": False}
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), bool(terminated), truncated, info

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

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def finish_step(self, info: dict, t0: float, end_metrics: dict | None = None):
        """Common end of a task step: the time cost since ``t0``, the episode's metrics and
        success bonus when ``end_metrics`` is given, and the reward as the sum of the
        ``reward_*`` terms of ``info``. Returns (obs, reward, terminated, info)."""
        info["reward_time"] = -TIME_COST * (self.data.time - t0)
        done = end_metrics is not None
        if done:
            info.update(end_metrics)
            info["reward_success"] = 1.0 if info["is_success"] else 0.0
            self._needs_reset = True
        reward = sum(v for k, v in info.items() if k.startswith("reward_"))
        return self._observation(), reward, done, info

    # -- task hooks ---------------------------------------------------------------------------
    def _task_step(self, action):  # -> obs, reward, terminated, info
        raise NotImplementedError

    def _observation(self):
        raise NotImplementedError
