"""Shared fixtures for the simulator tests.

MUJOCO_GL must be set before anything imports mujoco, so it is set here at import time.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tactofind_envs import constants as C  # noqa: E402
from tactofind_envs.world import scene  # noqa: E402
from tactofind_envs.world.controllers import Controller, StopRule  # noqa: E402
from tactofind_envs.world.hand import Hand  # noqa: E402
from tactofind_envs.world.primitives import PrimitiveAsset  # noqa: E402
from tactofind_envs.world.scene import Placement  # noqa: E402
from tactofind_envs.world.sensing import SensingModel  # noqa: E402
from tactofind_envs.world.settings import WorldSettings  # noqa: E402


class Rig:
    """A compiled scene with its data, hand indices and a controller, outside any env.

    Its sensing and stop rule are those of ``scenario`` (default "ideal": exact, instant
    touch, so tests of the mechanics measure the mechanics), overridden by ``world``."""

    def __init__(self, assets, static: bool, positions=None, fingers=C.PROBE_FINGER_POSE,
                 mount=C.HOME_MOUNT, scenario: str = "ideal", seed: int = 0, **world):
        self.scene = scene.compile_scene(assets, static=static)
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.hand = Hand(self.model)
        if positions is not None:
            placements = []
            for asset, xy in zip(assets, positions, strict=True):
                pose = asset.stable_poses[0]
                pos = np.array([xy[0], xy[1], pose.z + (0.0 if static else scene.DROP_CLEARANCE)])
                placements.append(Placement(pos, np.array(pose.quat), pose.radius_xy, pose.height))
            scene.apply_placements(self.scene, self.data, placements)
        self.hand.set_home(self.data, mount=mount, fingers=fingers)
        mujoco.mj_forward(self.model, self.data)
        self.settings = WorldSettings.from_keywords(scenario, world, {"num_objects": len(assets)})
        self.sensing = SensingModel(self.settings, self.model.opt.timestep)
        self.sensing.rng = np.random.default_rng(seed)
        self.controller = Controller(self.model, self.data, self.hand, self.sensing,
                                     StopRule.from_settings(self.settings))

    def forces(self) -> np.ndarray:
        return self.hand.touch_forces(self.data)

    def contacts(self, data) -> np.ndarray:
        return self.hand.touch_forces(data) > C.CONTACT_THRESHOLD_N

    def tip_contacts(self, finger: int, other_geoms) -> list[int]:
        """Indices of active contacts between a fingertip geom and any of ``other_geoms``."""
        tip = self.hand.tip_geoms[finger]
        out = []
        for i in range(self.data.ncon):
            g = self.data.contact.geom[i]
            if (tip in g) and (g[0] in other_geoms or g[1] in other_geoms):
                out.append(i)
        return out


PRESS_BOX = PrimitiveAsset("press_box", "box", (0.03, 0.03, 0.04))


@pytest.fixture
def box_rig():
    """A fixed 6 x 6 x 8 cm box at the bin centre, hand parked above it."""
    return Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)])
