"""Scene assembly with MjSpec: the hand-and-bin scene plus K free objects.

Compiling is the slow part (tens of ms for meshes), so compiled models are cached per set of
objects; an env takes a private copy of the cached model, because per-episode friction and mass
randomisation edit model fields in place. Object poses are drawn here too: each object in one of
its stable resting poses with random yaw, non-overlapping and clear of the bin walls.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from tactofind_envs import constants as C
from tactofind_envs import paths

WALL_CLEARANCE = 0.015  # m between an object's footprint circle and the inner wall
MAX_FOOTPRINT = 0.09  # m, with poses="stable", resting poses wider than this (long objects lying
# down) are skipped when the object has a more compact one, so five objects fit in the 0.5 m bin
CLUSTER_JOIN = 0.75  # clustered scenes: chance that an object joins an earlier one's group
CLUSTER_TOUCH = 0.001  # m, clustered neighbours are closed up to this gap, then settle
DROP_CLEARANCE = 0.001  # m above the resting height, so nothing starts in contact


@dataclass(frozen=True)
class ObjectIndex:
    """Where one attached object lives in the compiled model."""

    body: int
    qpos: int  # address of its free joint's 7 qpos (-1 for static objects)
    dof: int  # address of its 6 dofs (-1 for static objects)
    geoms: np.ndarray  # its collision geoms


@dataclass(frozen=True)
class CompiledScene:
    model: mujoco.MjModel
    objects: tuple[ObjectIndex, ...]
    static: bool


def object_prefix(k: int) -> str:
    return f"{C.OBJECT_PREFIX}{k}_"


def _build_spec(assets: Sequence, static: bool) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(paths.scene_xml()))
    for key in list(spec.keys):  # keyframes would not cover the objects' joints
        spec.delete(key)
    for k, asset in enumerate(assets):
        child = asset.build_spec()
        frame = spec.worldbody.add_frame()
        body = frame.attach_body(child.body("object"), object_prefix(k), "")
        if not static:
            body.add_freejoint(name=f"{object_prefix(k)}free")
    return spec


@functools.lru_cache(maxsize=32)
def _compile_cached(assets: tuple, static: bool) -> CompiledScene:
    model = _build_spec(assets, static).compile()
    mount_z = model.body(C.MOUNT_Z_BODY).id
    gravity = -model.opt.gravity[2]
    model.actuator_biasprm[model.actuator("dclaw_mount_z").id, 0] = (
        model.body_subtreemass[mount_z] * gravity
    )
    indices = []
    for k in range(len(assets)):
        body = model.body(f"{object_prefix(k)}object").id
        geoms = np.flatnonzero(
            (model.geom_bodyid == body) & (model.geom_contype != 0)
        ).astype(np.int32)
        if static:
            indices.append(ObjectIndex(body, -1, -1, geoms))
        else:
            joint = model.joint(f"{object_prefix(k)}free").id
            indices.append(
                ObjectIndex(body, int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint]), geoms)
            )
    return CompiledScene(model, tuple(indices), static)


def compile_scene(assets: Sequence, static: bool = False) -> CompiledScene:
    """Compile the scene with these objects (cached); the returned model is a private copy."""
    cached = _compile_cached(tuple(assets), bool(static))
    return CompiledScene(copy.copy(cached.model), cached.objects, cached.static)


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


class PlacementError(ValueError):
    """Random placement found no spot for an object clear of the others (a redraw may)."""


@dataclass(frozen=True)
class Placement:
    pos: np.ndarray  # (3,) world position of the object's origin
    quat: np.ndarray  # (4,) world orientation (w, x, y, z)
    radius_xy: float
    height: float
    anchor: int = -1  # clustered scenes: the earlier object this one was placed against


def check_fits(assets: Sequence, num_objects: int, gap: float = 0.01) -> None:
    """Raise PlacementError (a ValueError) when even the num_objects most compact objects,
    each in its most compact resting pose, cannot fit in the bin (an area bound for random
    placement); other objects may."""
    free_side = 2 * (C.BIN_HALF_SIZE - WALL_CLEARANCE)
    radii = sorted(min(p.radius_xy for p in a.stable_poses) for a in assets)
    needed = sum(math.pi * (r + gap / 2) ** 2 for r in radii[:num_objects])
    # Random sequential placement of discs rarely exceeds ~50 % coverage.
    if needed > 0.5 * free_side**2:
        raise PlacementError(
            f"num_objects={num_objects} objects of these sizes do not fit in the "
            f"{2 * C.BIN_HALF_SIZE:.2f} m bin; use fewer objects (their footprints need "
            f"{needed:.3f} m^2 of the {0.5 * free_side ** 2:.3f} m^2 usable)"
        )


def _pose_choices(asset, any_pose: bool):
    """The resting poses a scene may use and their probabilities."""
    if any_pose:
        poses = list(asset.stable_poses)
    else:
        compact = [p for p in asset.stable_poses if p.radius_xy <= MAX_FOOTPRINT]
        poses = compact or [min(asset.stable_poses, key=lambda p: p.radius_xy)]
    probs = np.array([p.probability for p in poses], float)
    return poses, probs / probs.sum()


def sample_placements(
    rng: np.random.Generator, assets: Sequence, gap: float = 0.01, any_pose: bool = False,
    clustered: bool = False, max_tries: int = 2000,
) -> list[Placement]:
    """Resting poses inside the bin, one per asset, in the assets' order, footprint circles at
    least ``gap`` apart. ``any_pose`` draws from every resting pose (lying cylinders, tall
    slender ones), not only compact ones. ``clustered`` puts each object after the first, with
    chance CLUSTER_JOIN, against an earlier one (close_clusters then closes the gap)."""
    placements: list[Placement] = []
    for asset in assets:
        poses, probs = _pose_choices(asset, any_pose)
        join = clustered and placements and rng.random() < CLUSTER_JOIN
        for _ in range(max_tries):
            pose = poses[int(rng.choice(len(poses), p=probs))]
            limit = C.BIN_HALF_SIZE - WALL_CLEARANCE - pose.radius_xy
            if limit <= 0:
                raise ValueError(f"object {asset.name!r} is too large for the bin")
            anchor = -1
            if join:
                anchor = int(rng.integers(len(placements)))
                other = placements[anchor]
                angle = rng.uniform(-math.pi, math.pi)
                reach = other.radius_xy + pose.radius_xy + gap + 1e-4
                xy = other.pos[:2] + reach * np.array([math.cos(angle), math.sin(angle)])
                if np.abs(xy).max() > limit:
                    continue
            else:
                xy = rng.uniform(-limit, limit, size=2)
            if all(
                np.hypot(*(xy - p.pos[:2])) > pose.radius_xy + p.radius_xy + gap
                for p in placements
            ):
                quat = quat_mul(yaw_quat(rng.uniform(-math.pi, math.pi)), pose.quat)
                pos = np.array([xy[0], xy[1], pose.z + DROP_CLEARANCE])
                placements.append(Placement(pos, quat, pose.radius_xy, pose.height, anchor))
                break
        else:
            raise PlacementError(
                f"num_objects={len(assets)}: could not place object {asset.name!r} clear of "
                f"the others after {max_tries} tries; use fewer or smaller objects"
            )
    return placements


def _object_distance(model, data, a: ObjectIndex, b: ObjectIndex, distmax: float = 0.2) -> float:
    """Smallest signed distance between two objects' collision geoms, m."""
    return min(mujoco.mj_geomDistance(model, data, int(ga), int(gb), distmax, None)
               for ga in a.geoms for gb in b.geoms)


def close_clusters(scene: CompiledScene, model, data, placements: list[Placement]) -> list[Placement]:
    """Slide each clustered object towards its anchor until their surfaces are CLUSTER_TOUCH
    apart (footprint circles are loose bounds, so neighbours would not touch otherwise),
    never into a third object. Free objects only; returns the updated placements."""
    if scene.static:
        return placements
    placements = list(placements)
    for k, placement in enumerate(placements):
        if placement.anchor < 0:
            continue
        obj, anchor = scene.objects[k], scene.objects[placement.anchor]
        for _ in range(4):
            mujoco.mj_kinematics(model, data)
            gap = _object_distance(model, data, obj, anchor)
            if gap <= 2 * CLUSTER_TOUCH:
                break
            here = data.qpos[obj.qpos:obj.qpos + 2].copy()
            toward = data.qpos[anchor.qpos:anchor.qpos + 2] - here
            shift = (gap - CLUSTER_TOUCH) * toward / max(np.linalg.norm(toward), 1e-9)
            data.qpos[obj.qpos:obj.qpos + 2] = here + shift
            mujoco.mj_kinematics(model, data)
            others = [o for i, o in enumerate(scene.objects) if i not in (k, placement.anchor)]
            if any(_object_distance(model, data, obj, o) < CLUSTER_TOUCH for o in others):
                data.qpos[obj.qpos:obj.qpos + 2] = here  # it would run into a third object
                break
        pos = placement.pos.copy()
        pos[:2] = data.qpos[obj.qpos:obj.qpos + 2]
        placements[k] = Placement(pos, placement.quat, placement.radius_xy, placement.height,
                                  placement.anchor)
    return placements


def apply_placements(scene: CompiledScene, data: mujoco.MjData, placements) -> None:
    """Write the object poses into data (free objects) or the model (static objects)."""
    model = scene.model
    for index, placement in zip(scene.objects, placements, strict=True):
        if scene.static:
            model.body_pos[index.body] = placement.pos
            model.body_quat[index.body] = placement.quat
        else:
            data.qpos[index.qpos : index.qpos + 3] = placement.pos
            data.qpos[index.qpos + 3 : index.qpos + 7] = placement.quat
            data.qvel[index.dof : index.dof + 6] = 0.0


def object_positions(scene: CompiledScene, data: mujoco.MjData) -> np.ndarray:
    """(K, 3) world positions of the objects' centers of mass (ground truth, for info only)."""
    return np.array([data.xipos[o.body] for o in scene.objects]).reshape(-1, 3)


def object_up_axes(scene: CompiledScene, data: mujoco.MjData) -> np.ndarray:
    """(K, 3) each object's body z axis in the world frame (ground truth, for tipping)."""
    return np.array([data.xmat[o.body].reshape(3, 3)[:, 2] for o in scene.objects]).reshape(-1, 3)
