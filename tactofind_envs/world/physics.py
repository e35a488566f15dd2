"""PhysicsWorld: the default backend, MuJoCo dynamics with guarded-move controllers.

The hand moves only through its actuators (position servos of finite gain); touch comes from
MuJoCo's touch sensors through the sensing model; objects are free bodies that move when
pushed. The scene with a given set of objects is compiled once and cached (tactofind_envs.scene);
friction and mass are edited in the model each episode.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs import scene
from tactofind_envs.controllers import Controller, StopRule
from tactofind_envs.grasping import cage_and_lift, hold_lifted
from tactofind_envs.hand import Hand
from tactofind_envs.tapping import Tapper
from tactofind_envs.world.base import GraspResult, ProbeResult, TapResult, World
from tactofind_envs.world.sensing import SensingModel
from tactofind_envs.world.settings import WorldSettings

INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT}
SETTLE_SECONDS = 0.3  # objects settle this long after placement, before the episode starts
PLACEMENT_REDRAWS = 20  # draws of a new object set when one does not fit in the bin
# Joint control: largest change of each setpoint per env step (action 1.0).
JOINT_DELTA = np.array([0.01, 0.01, 0.01, 0.05] + [0.1] * 9)
# Objects waiting outside the bin during a presentation stand on the table in a row here (m).
PARK_X, PARK_Y0, PARK_DY = 0.6, -0.3, 0.15


class PhysicsWorld(World):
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
        self.substep_callback = None  # called after every substep of a macro action (video)
        self._scene_assets: tuple | None = None
        self.on_model_change = None  # called with no arguments when a new model is loaded
        self._load_scene(pool[: settings.num_objects])
        self.sensing = SensingModel(settings, self.model.opt.timestep)

    # -- scene ------------------------------------------------------------------------------
    def _load_scene(self, assets: tuple) -> None:
        """Switch to a compiled scene with these objects (compiled once, then cached)."""
        if assets == self._scene_assets:
            return
        self.scene = scene.compile_scene(assets, static=self.settings.static_objects)
        self.model = self.scene.model
        self.model.opt.integrator = INTEGRATORS[self.settings.integrator]
        self.data = mujoco.MjData(self.model)
        self.hand = Hand(self.model)
        self.objects = list(assets)
        self._scene_assets = assets
        bodies = [o.body for o in self.scene.objects]
        self._base_mass = self.model.body_mass[bodies].copy()
        self._base_inertia = self.model.body_inertia[bodies].copy()
        self._world_geoms = np.array(
            [self.model.geom(n).id for n in (C.TABLE_GEOM, *C.BIN_WALL_GEOMS)]
        )
        self._hand_geoms = np.flatnonzero(self.model.geom_contype == C.HAND_CONTYPE)
        if self.on_model_change is not None:
            self.on_model_change()

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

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
        object_geoms = np.concatenate([o.geoms for o in self.scene.objects])
        model.geom_friction[object_geoms, 0] = self.settings.friction
        model.geom_friction[self._world_geoms, 0] = self.settings.friction
        model.geom_friction[self._hand_geoms, 0] = C.HAND_FRICTION_FLOOR
        tip_friction = self.settings.tip_friction
        model.geom_friction[self.hand.tip_geoms, 0] = (
            C.HAND_FRICTION_FLOOR if tip_friction is None else tip_friction)
        if self.settings.mass_range is not None:
            bodies = [o.body for o in self.scene.objects]
            masses = rng.uniform(*self.settings.mass_range, size=len(bodies))
            scale = masses / self._base_mass
            model.body_mass[bodies] = masses
            model.body_inertia[bodies] = self._base_inertia * scale[:, None]

    def reset(self, rng: np.random.Generator, options: dict | None = None) -> None:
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
        self._load_scene(assets)
        self.set_island_sleep(self.settings.island_sleep)
        mujoco.mj_resetData(self.model, self.data)
        self.sensing.rng = rng
        self._randomise_physics(rng)
        self.placements = placements
        scene.apply_placements(self.scene, self.data, self.placements)
        if self.settings.clustered:
            self.placements = scene.close_clusters(self.scene, self.model, self.data,
                                                   self.placements)
        self.hand.set_home(self.data)
        mujoco.mj_forward(self.model, self.data)
        self.controller = Controller(
            self.model, self.data, self.hand, self.sensing, self.stop_rule, self.substep_callback
        )
        self.tapper = Tapper(self.controller)
        self.controller.hold(SETTLE_SECONDS)
        self.mark_start()

    def set_island_sleep(self, on: bool) -> None:
        """MuJoCo's island sleeping: resting objects stop being simulated until touched or
        moved (the hand's actuated tree never sleeps, MuJoCo's rule); off, every body is awake."""
        flag = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        if on:
            self.model.opt.enableflags |= flag
        else:
            self.model.opt.enableflags &= ~flag

    def place(self, placements, settle: float = SETTLE_SECONDS) -> None:
        """Put the objects at these poses (scene.Placement, one per object) and let them settle."""
        scene.apply_placements(self.scene, self.data, placements)
        self.controller.hold(settle)

    def present_alone(self, index: int) -> None:
        presentation = []
        for k, asset in enumerate(self.objects):
            pose = asset.stable_poses[0]
            if k == index:
                pos = np.array([0.0, 0.0, pose.z + scene.DROP_CLEARANCE])
            else:
                pos = np.array([PARK_X, PARK_Y0 + PARK_DY * k, pose.z + scene.DROP_CLEARANCE])
            quat = scene.quat_mul(scene.yaw_quat(0.0), pose.quat)
            presentation.append(scene.Placement(pos, quat, pose.radius_xy, pose.height))
        self.place(presentation)

    def restore_placements(self) -> None:
        self.place(self.placements)

    # -- sensing ------------------------------------------------------------------------------
    def read_contacts(self, data: mujoco.MjData) -> np.ndarray:
        """Binary contact per fingertip now (threshold and force noise; no latency)."""
        return self.sensing.classify(data.sensordata[self.hand.touch_slice])

    # -- macro actions ------------------------------------------------------------------------
    def probe(self, xy) -> ProbeResult:
        ctl, hand, data = self.controller, self.hand, self.data
        lowest_now = hand.tip_positions(data)[:, 2].min() - C.TIP_RADIUS
        safe_z = float(hand.mount_position(data)[2] + C.SAFE_TIP_HEIGHT - lowest_now)
        ctl.move_fingers(C.PROBE_FINGER_POSE)
        ctl.move_mount((xy[0], xy[1], safe_z), yaw=0.0)
        result = ctl.descend()
        ctl.move_mount((xy[0], xy[1], safe_z))
        self.tapper.level = None  # the hand left any tapping position
        stop = float(result.tips[:, 2].min() - C.TIP_RADIUS)
        return ProbeResult(result.contact, result.tips, result.area, result.stopped_on_contact,
                           result.force_stop, stop)

    def tap(self, center, level: int) -> TapResult:
        center = self.tapper.go_to(center, level)
        result = self.tapper.tap()
        return TapResult(center, result.contact, result.tips, result.area)

    def grasp(self, center, level: int, rest_heights: np.ndarray | None = None) -> GraspResult:
        """``rest_heights`` (K,) m: the heights a lift is measured from (default: now)."""
        rest = self.object_positions()[:, 2].copy() if rest_heights is None else rest_heights
        attempt = cage_and_lift(self.tapper, center, level, self.settings.grasp_squeeze)
        contact = self.read_contacts(self.data)
        lifted = hold_lifted(self.controller, lambda: self.object_positions()[:, 2], rest)
        return GraspResult(attempt.caged, contact, attempt.contact_area, lifted,
                           attempt.surface_tilt)

    def joint_step(self, action: np.ndarray) -> np.ndarray:
        action = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        self.controller.step_setpoints(action * JOINT_DELTA, self.frame_skip)
        forces = self.hand.touch_history(self.data, self.frame_skip)
        return self.sensing.classify(forces).any(axis=1)

    def lift_clear(self) -> None:
        self.tapper.lift_clear()

    def hover(self, xy) -> None:
        self.controller.move_mount((xy[0], xy[1], C.HOME_MOUNT[2]))

    # -- robot readings -----------------------------------------------------------------------
    def robot_observation(self, contact: np.ndarray, area: np.ndarray | None = None) -> dict:
        area = self.hand.contact_area(self.data) if area is None else area
        data, hand = self.data, self.hand
        tips = self.sensing.noisy_tips(data.site_xpos[hand.tip_sites])
        return {
            "tip_pos": tips.astype(np.float32).reshape(-1),
            "contact": contact.astype(np.float32),
            "contact_area": np.minimum(area, C.MAX_CONTACT_AREA).astype(np.float32),
            "joints": data.qpos[hand.qpos_slice].astype(np.float32),
        }

    def tip_positions(self) -> np.ndarray:
        return self.sensing.noisy_tips(self.hand.tip_positions(self.data))

    def object_positions(self) -> np.ndarray:
        return scene.object_positions(self.scene, self.data)

    def object_up_axes(self) -> np.ndarray:
        return scene.object_up_axes(self.scene, self.data)
