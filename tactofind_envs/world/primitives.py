"""Primitive objects (cylinder, box, sphere) with the same interface as the mesh object set.

They make physics tests exact (a cylinder of known radius, a fixed box to press on) and give the
scene something to hold before a mesh set is chosen. Their fields mirror
``tactofind_envs.objects.ObjectAsset``: name, family, split, mass, volume, extents,
stable_poses and build_spec().
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from tactofind_envs import constants as C


@dataclass(frozen=True)
class RestPose:
    """A resting orientation: quaternion (w, x, y, z), height of the origin, footprint radius."""

    quat: tuple[float, float, float, float]
    z: float
    probability: float
    radius_xy: float
    height: float


@dataclass(frozen=True)
class PrimitiveAsset:
    """An object made of one MuJoCo primitive geom, with uniform density."""

    name: str
    shape: str  # "cylinder" | "box" | "sphere"
    size: tuple[float, ...]  # MuJoCo geom size: (r, half_h) | (hx, hy, hz) | (r,)
    density: float = 500.0
    family: str = "primitive"
    split: str = "primitive"
    rgba: tuple[float, float, float, float] = (0.8, 0.45, 0.2, 1.0)

    @property
    def volume(self) -> float:
        if self.shape == "cylinder":
            r, h = self.size
            return math.pi * r * r * 2 * h
        if self.shape == "box":
            hx, hy, hz = self.size
            return 8 * hx * hy * hz
        (r,) = self.size
        return 4 / 3 * math.pi * r**3

    @property
    def mass(self) -> float:
        return self.density * self.volume

    @property
    def extents(self) -> tuple[float, float, float]:
        if self.shape == "cylinder":
            r, h = self.size
            return (2 * r, 2 * r, 2 * h)
        if self.shape == "box":
            return tuple(2 * s for s in self.size)
        (r,) = self.size
        return (2 * r, 2 * r, 2 * r)

    @property
    def stable_poses(self) -> tuple[RestPose, ...]:
        half_height = self.extents[2] / 2
        radius = math.hypot(self.extents[0], self.extents[1]) / 2
        if self.shape == "cylinder":
            radius = self.size[0]
        return (RestPose((1.0, 0.0, 0.0, 0.0), half_height, 1.0, radius, 2 * half_height),)

    def build_spec(self) -> mujoco.MjSpec:
        spec = mujoco.MjSpec()
        body = spec.worldbody.add_body(name="object")
        geom_type = {
            "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
            "box": mujoco.mjtGeom.mjGEOM_BOX,
            "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
        }[self.shape]
        size = list(self.size) + [0.0] * (3 - len(self.size))
        body.add_geom(
            name="collision", type=geom_type, size=size, density=self.density, group=3,
            contype=1, conaffinity=3, friction=list(C.OBJECT_FRICTION), rgba=list(self.rgba),
        )
        body.add_geom(
            name="visual", type=geom_type, size=size, density=0, group=2, contype=0,
            conaffinity=0, rgba=list(self.rgba),
        )
        return spec


def default_primitives() -> tuple[PrimitiveAsset, ...]:
    """Five household-sized primitives (8-12 cm across), used when no mesh set is given."""
    return (
        PrimitiveAsset("cylinder_m", "cylinder", (0.04, 0.06), rgba=(0.85, 0.4, 0.2, 1)),
        PrimitiveAsset("box_m", "box", (0.04, 0.035, 0.05), rgba=(0.2, 0.5, 0.85, 1)),
        PrimitiveAsset("cylinder_wide", "cylinder", (0.055, 0.035), rgba=(0.3, 0.75, 0.35, 1)),
        PrimitiveAsset("box_tall", "box", (0.03, 0.03, 0.08), rgba=(0.8, 0.75, 0.2, 1)),
        PrimitiveAsset("box_flat", "box", (0.05, 0.04, 0.025), rgba=(0.7, 0.3, 0.7, 1)),
    )
