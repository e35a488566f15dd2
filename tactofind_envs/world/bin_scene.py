"""BinScene: the part of a World both backends share.

The object draw, their placement in the bin, per-episode friction and mass, the reset's
physics settle (so a seed gives the same settled scene in either backend), ground truth for
metrics, and the robot readings (observation keys through the sensing model). The compiled
MuJoCo scene for a set of objects is cached (tactofind_envs.world.scene).
"""

from __future__ import annotations

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world import scene
from tactofind_envs.world.controllers import Controller, StopRule
from tactofind_envs.world.free_air import FreeAir
from tactofind_envs.world.hand import Hand
from tactofind_envs.world.sensing import SensingModel
from tactofind_envs.world.settings import WorldSettings

INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT}
SETTLE_SECONDS = 0.3  # objects settle this long after placement, before the episode starts
PLACEMENT_REDRAWS = 20  # draws of a new object set when one does not fit in the bin
# Objects waiting outside the bin during a presentation stand on the table in a row here (m).
PARK_X, PARK_Y0, PARK_DY = 0.6, -0.3, 0.15


class BinScene:
    """The D'Claw on its mount over the bin, K free objects drawn from ``pool`` per episode."""

    def __init__(self, settings: WorldSettings, pool: tuple):
        self.settings = settings
        self.pool = pool
        if len(pool) < settings.num_objects:
            raise ValueError(
                f"num_objects={settings.num_objects} exceeds the {len(pool)} objects available"
            )
        scene.check_fits(pool, settings.num_objects, settings.min_gap)
        self.frame_skip = settings.frame_skip
        self.stop_rule = StopRule.from_settings(settings)
        self._assets: tuple | None = None
        self.on_model_change = None  # called with no arguments when a new model is loaded
        self._load(pool[: settings.num_objects])
        self.sensing = SensingModel(settings, self.model.opt.timestep)

    # -- the compiled scene -----------------------------------------------------------------
    def _load(self, assets: tuple) -> None:
        """Switch to a compiled scene with these objects (compiled once, then cached)."""
        if assets == self._assets:
            return
        self.compiled = scene.compile_scene(assets, static=self.settings.static_objects)
        self.model = self.compiled.model
        self.model.opt.integrator = INTEGRATORS[self.settings.integrator]
        self.data = mujoco.MjData(self.model)
        self.hand = Hand(self.model)
        self.objects = list(assets)
        self._assets = assets
        bodies = [o.body for o in self.compiled.objects]
        self.base_mass = self.model.body_mass[bodies].copy()
        self.base_inertia = self.model.body_inertia[bodies].copy()
        self._world_geoms = np.array(
            [self.model.geom(n).id for n in (C.TABLE_GEOM, *C.BIN_WALL_GEOMS)]
        )
        self._hand_geoms = np.flatnonzero(self.model.geom_contype == C.HAND_CONTYPE)
        self.free_air = FreeAir(self.model, self.data, self.hand)
        if self.on_model_change is not None:
            self.on_model_change()

    @property
    def dt(self) -> float:
        """Seconds of simulated time per joint-control step."""
        return self.model.opt.timestep * self.frame_skip

    # -- an episode's objects ---------------------------------------------------------------
    def _draw_assets(self, rng: np.random.Generator) -> tuple:
        """The scene's objects, in the order drawn: never the pool's order, which is grouped by
        family and would tell an agent which index holds the target's family."""
        picks = rng.choice(len(self.pool), self.settings.num_objects, replace=False)
        return tuple(self.pool[i] for i in picks)

    def _assets_by_name(self, names) -> tuple:
        by_name = {a.name: a for a in self.pool}
        missing = [n for n in names if n not in by_name]
        if missing or len(names) != self.settings.num_objects:
            raise ValueError(
                f"options['objects']={names!r}: need {self.settings.num_objects} names from the pool"
                + (f"; unknown: {missing}" if missing else "")
            )
        return tuple(by_name[n] for n in names)

    def _randomise_physics(self, rng: np.random.Generator) -> None:
        """Friction: objects, table and bin at ``friction``; the hand at a floor, so that the
        larger-of-two rule gives every object contact the object's friction; the tips at
        ``tip_friction`` when set (a tip-object pair then takes the larger of the two)."""
        model = self.model
        object_geoms = np.concatenate([o.geoms for o in self.compiled.objects])
        model.geom_friction[object_geoms, 0] = self.settings.friction
        model.geom_friction[self._world_geoms, 0] = self.settings.friction
        model.geom_friction[self._hand_geoms, 0] = C.HAND_FRICTION_FLOOR
        tip_friction = self.settings.tip_friction
        model.geom_friction[self.hand.tip_geoms, 0] = (
            C.HAND_FRICTION_FLOOR if tip_friction is None else tip_friction)
        if self.settings.mass_range is not None:
            bodies = [o.body for o in self.compiled.objects]
            masses = rng.uniform(*self.settings.mass_range, size=len(bodies))
            scale = masses / self.base_mass
            model.body_mass[bodies] = masses
            model.body_inertia[bodies] = self.base_inertia * scale[:, None]

    def reset(self, rng: np.random.Generator, options: dict | None = None,
              on_substep=None) -> None:
        """Draw objects and resting poses, park the hand, let the objects settle for
        SETTLE_SECONDS under MuJoCo dynamics (``on_substep()`` after every substep)."""
        options = options or {}
        names = options.get("objects")
        assets = self._assets_by_name(names) if names is not None else self._draw_assets(rng)
        for attempt in range(PLACEMENT_REDRAWS):
            try:
                placements = scene.sample_placements(
                    rng, assets, gap=self.settings.min_gap, any_pose=self.settings.poses == "any",
                    clustered=self.settings.clustered)
                break
            except ValueError:
                if names is not None or attempt == PLACEMENT_REDRAWS - 1:
                    raise
                assets = self._draw_assets(rng)
        self._load(assets)
        self.set_island_sleep(self.settings.island_sleep)
        mujoco.mj_resetData(self.model, self.data)
        self.sensing.rng = rng
        self.sensing.reset()
        self._randomise_physics(rng)
        self.placements = placements
        scene.apply_placements(self.compiled, self.data, self.placements)
        if self.settings.clustered:
            self.placements = scene.close_clusters(self.compiled, self.model, self.data,
                                                   self.placements)
        self.hand.set_home(self.data)
        mujoco.mj_forward(self.model, self.data)
        self.servo(on_substep).hold(SETTLE_SECONDS)
        self.settled_qpos = self.data.qpos.copy()

    def servo(self, on_substep=None) -> Controller:
        """A servo controller of this scene's hand, holding the targets now in ``data.ctrl``
        (with free-air jumps when the ``fast_forward`` setting is on)."""
        free_air = self.free_air if self.settings.fast_forward else None
        return Controller(self.model, self.data, self.hand, self.sensing, self.stop_rule,
                          on_substep, free_air)

    def set_island_sleep(self, on: bool) -> None:
        """MuJoCo's island sleeping: resting objects stop being simulated until touched or
        moved (the hand's actuated tree never sleeps, MuJoCo's rule); off, every body is awake.
        Never on with static objects: they are bodies welded to the world, whose poses
        (``model.body_pos``, rewritten by placement) MuJoCo does not recompute while sleeping
        is enabled, so their geoms would stay where the model was compiled; with no free
        object there is nothing to put to sleep anyway."""
        flag = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        if on and not self.compiled.static:
            self.model.opt.enableflags |= flag
        else:
            self.model.opt.enableflags &= ~flag

    def presentation(self, index: int, clearance: float) -> list:
        """Placements with object ``index`` alone at the bin center in its most likely resting
        pose (yaw 0), the others parked on the table outside the bin, each ``clearance`` m
        above its resting height."""
        presentation = []
        for k, asset in enumerate(self.objects):
            pose = asset.stable_poses[0]
            xy = (0.0, 0.0) if k == index else (PARK_X, PARK_Y0 + PARK_DY * k)
            pos = np.array([xy[0], xy[1], pose.z + clearance])
            quat = scene.quat_mul(scene.yaw_quat(0.0), pose.quat)
            presentation.append(scene.Placement(pos, quat, pose.radius_xy, pose.height))
        return presentation

    # -- robot readings -----------------------------------------------------------------------
    def read_contacts(self, data: mujoco.MjData) -> np.ndarray:
        """The touch classifier on the forces now (threshold and force noise only: no frame,
        latency or misses); for tests of the sensor, never an observation."""
        return self.sensing.classify(data.sensordata[self.hand.touch_slice])

    def reported(self):
        """The latest reading the robot received (tactofind_envs.world.sensing.Reading)."""
        return self.sensing.latest

    def robot_observation(self, contact: np.ndarray, area: np.ndarray) -> dict:
        """The robot keys: ``contact`` and ``area`` of the readings that reported them (the
        World passes each contact's own reading's area), fingertip positions from the joint
        encoders with ``tip_position_noise``, the joint readings with ``joint_encoder_noise``."""
        data, hand = self.data, self.hand
        tips = self.sensing.noisy_tips(data.site_xpos[hand.tip_sites])
        return {
            "tip_pos": tips.astype(np.float32).reshape(-1),
            "contact": contact.astype(np.float32),
            "contact_area": np.minimum(area, C.MAX_CONTACT_AREA).astype(np.float32),
            "joints": self.sensing.noisy_joints(data.qpos[hand.qpos_slice]).astype(np.float32),
        }

    def tip_positions(self) -> np.ndarray:
        return self.sensing.noisy_tips(self.hand.tip_positions(self.data))

    # -- ground truth, for info and metrics only ----------------------------------------------
    def object_positions(self) -> np.ndarray:
        return scene.object_positions(self.compiled, self.data)

    def object_up_axes(self) -> np.ndarray:
        return scene.object_up_axes(self.compiled, self.data)
