"""`ObjectAsset`: one rigid object as the rest of the suite sees it, and its MuJoCo spec.

An asset is a small frozen record (names, mass, sizes, stable poses, paths to its two OBJ files)
so it pickles cheaply into vector-env workers; mesh data is only read in :meth:`build_spec`.
The spec holds one body named ``object`` without a joint: scenes attach it under a name prefix
and add a freejoint. Its frame is the object frame of the mesh files, whose origin is the centre
of mass. Collision is a handful of convex parts (group 3); the visual mesh (group 2) never
collides and has no mass, since the body's inertia is explicit (computed by trimesh).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np

from tactofind_envs.objects.meshio import read_obj

# Geom conventions shared with the scene (Menagerie style: visual group 2, collision group 3).
COLLISION_GROUP, VISUAL_GROUP = 3, 2
FRICTION = (0.5, 0.005, 0.0001)
BODY_NAME = "object"


@dataclasses.dataclass(frozen=True)
class StablePose:
    """A resting pose: rotate the object frame by ``quat`` (w, x, y, z) and lift it to ``z``.

    ``radius_xy`` bounds the footprint for any yaw about the vertical (max horizontal distance
    of a vertex from the origin) and ``height`` is the top of the object above the table.
    """

    quat: tuple[float, float, float, float]
    z: float
    probability: float
    radius_xy: float
    height: float

    @classmethod
    def from_dict(cls, d: dict) -> StablePose:
        return cls(quat=tuple(float(x) for x in d["quat"]), z=float(d["z"]),
                   probability=float(d["probability"]), radius_xy=float(d["radius_xy"]),
                   height=float(d["height"]))


@dataclasses.dataclass(frozen=True)
class ObjectAsset:
    """One object of a set: metadata plus the OBJ files its MuJoCo spec is built from."""

    name: str
    family: str
    split: str
    mass: float
    volume: float
    extents: tuple[float, float, float]
    stable_poses: tuple[StablePose, ...]
    inertia: tuple[float, float, float, float, float, float]  # ixx iyy izz ixy ixz iyz at the COM
    com: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    visual_path: str
    collision_path: str
    visual_sha256: str = ""
    collision_sha256: str = ""
    density: float = 500.0
    num_parts: int = 0
    seed: int | None = None
    source: str = "generated"

    @classmethod
    def from_entry(cls, entry: dict, root: Path, split: str | None = None) -> ObjectAsset:
        """An asset from a catalog entry whose file paths are relative to ``root``."""
        files = entry["files"]
        return cls(
            name=entry["name"], family=entry["family"], split=split or entry["split"],
            mass=float(entry["mass"]), volume=float(entry["volume"]),
            extents=tuple(float(x) for x in entry["extents"]),
            stable_poses=tuple(StablePose.from_dict(p) for p in entry["stable_poses"]),
            inertia=tuple(float(x) for x in entry["inertia"]),
            com=tuple(float(x) for x in entry["com"]),
            rgba=tuple(float(x) for x in entry["rgba"]),
            visual_path=str(Path(root) / files["visual"]["path"]),
            collision_path=str(Path(root) / files["collision"]["path"]),
            visual_sha256=files["visual"]["sha256"],
            collision_sha256=files["collision"]["sha256"],
            density=float(entry["density"]), num_parts=int(entry["num_parts"]),
            seed=entry.get("seed"), source=entry.get("source", "generated"),
        )

    def load_meshes(self) -> tuple[tuple[np.ndarray, np.ndarray], list[np.ndarray]]:
        """(visual vertices, faces) and the list of collision part vertex arrays."""
        visual = read_obj(Path(self.visual_path), self.visual_sha256)[0]
        parts = read_obj(Path(self.collision_path), self.collision_sha256)
        return (visual[1], visual[2]), [p[1] for p in parts]

    def build_spec(self) -> mujoco.MjSpec:
        """A fresh spec: worldbody holds one jointless body ``object`` (see module docstring)."""
        (vv, vf), parts = self.load_meshes()
        return object_spec(vv, vf, parts, self.mass, self.com, self.inertia, self.rgba)


def object_spec(visual_verts: np.ndarray, visual_faces: np.ndarray, parts: list[np.ndarray],
                mass: float, com, inertia, rgba) -> mujoco.MjSpec:
    """Build the object's MjSpec from in-memory arrays (also used before files exist)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    body = spec.worldbody.add_body(name=BODY_NAME)
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = [float(x) for x in com]
    body.fullinertia = [float(x) for x in inertia]
    for i, verts in enumerate(parts):
        mesh_name = f"{BODY_NAME}_col{i:02d}"
        spec.add_mesh(name=mesh_name, uservert=np.asarray(verts, np.float64).ravel().tolist(),
                      inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX, maxhullvert=64)
        body.add_geom(name=mesh_name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name,
                      group=COLLISION_GROUP, contype=1, conaffinity=3, condim=3,
                      friction=list(FRICTION), density=0.0, rgba=[0.5, 0.5, 0.5, 0.0])
    spec.add_mesh(name=f"{BODY_NAME}_visual", uservert=np.asarray(visual_verts).ravel().tolist(),
                  userface=np.asarray(visual_faces, np.int32).ravel().tolist(),
                  inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL)
    body.add_geom(name=f"{BODY_NAME}_visual", type=mujoco.mjtGeom.mjGEOM_MESH,
                  meshname=f"{BODY_NAME}_visual", group=VISUAL_GROUP, contype=0, conaffinity=0,
                  density=0.0, rgba=[float(x) for x in rgba])
    return spec
