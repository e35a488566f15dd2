"""The steps of importing one user mesh, each run in an isolated worker process.

:func:`prepare` reads the file(s), guesses the unit when the size is implausible, repairs the
mesh into one closed solid (:mod:`tactofind_envs.objects.builder.repair`), scales it and writes the
visual mesh to ``prepared.npz`` in the object's build folder. A :class:`MeshError` here is a
refusal (no usable geometry). Then :func:`decompose` tries the methods of :data:`METHODS` in
order, each in a fresh worker, until one yields an object that passes the physical checks of
the generated set (positive volume, mass in range, at least one resting pose that MuJoCo
confirms):

``coacd``             coacd as the generated set runs it (``preprocess_mode="off"``); a nearly
                      convex mesh takes its convex hull instead (recorded as ``convex``);
``coacd-preprocess``  coacd with its own manifold preprocessing;
``voxel-coacd``       coacd on a voxel remesh of the solid (repairs self-intersections);
``hull``              a single convex hull (always possible; the last resort).

The decomposer is injectable: ``decomposer`` names a function ``"module:function"`` that the
worker imports, with the signature of :func:`coacd_decomposer`. Tests pass fakes that crash
or hang to prove that the caller survives both.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from tactofind_envs.extras import import_extra
from tactofind_envs.objects.builder.process import (
    capped_parts,
    coacd_raw,
    convex_part,
    finish_object,
    manifold_to_trimesh,
    nearly_convex,
    prepare_visual,
)
from tactofind_envs.objects.builder.repair import read_mesh, repair, solid_extents, voxel_remesh
from tactofind_envs.objects.errors import MeshError

trimesh = import_extra("trimesh", "objects")

METHODS = ("coacd", "coacd-preprocess", "voxel-coacd", "hull")
FIRST_CHOICE = ("coacd", "convex")  # methods that are not a fallback (for --strict)
DEFAULT_DECOMPOSER = "tactofind_envs.objects.builder.stages:coacd_decomposer"
PREPARED = "prepared.npz"
MAX_VISUAL_FACES = 20_000
MIN_COVERAGE = 0.6  # parts' total volume / object volume below which a decomposition lost shape
KEEP_SIZE = (0.01, 0.3)  # m: a largest dimension in this range is taken as metres
UNITS = (("millimetres", 1e-3), ("centimetres", 1e-2), ("inches", 0.0254), ("kilometres", 1e3))
UNIT_FIT = (0.02, 0.3)  # m: a unit is guessed when it brings the size into this range
FALLBACK_SIZE = 0.12  # m: largest dimension when no unit fits


def coacd_decomposer(vertices: np.ndarray, faces: np.ndarray, seed: int,
                     preprocess: bool) -> list[np.ndarray]:
    """The default decomposer: coacd with the set's settings (vertex arrays of the parts)."""
    return coacd_raw(vertices, faces, seed, preprocess=preprocess)


def resolve(name: str):
    """The function named ``"module:function"`` (imported in the worker)."""
    module, _, attr = name.partition(":")
    if not module or not attr:
        raise ValueError(f"decomposer={name!r}: give it as 'module:function'")
    return getattr(importlib.import_module(module), attr)


def unit_scale(largest: float, rescale: float | None) -> tuple[float, str | None]:
    """(scale factor to metres, warning or None) for a mesh whose largest dimension is given."""
    if not np.isfinite(largest) or largest <= 0:
        raise MeshError("the mesh has no extent")
    if rescale is not None:
        return float(rescale) / largest, None
    if KEEP_SIZE[0] <= largest <= KEEP_SIZE[1]:
        return 1.0, None
    for unit, factor in UNITS:
        if UNIT_FIT[0] <= largest * factor <= UNIT_FIT[1]:
            return factor, (f"largest dimension {largest:.4g} read as {unit} "
                            f"({largest * factor:.3g} m); pass rescale to choose the size")
    return FALLBACK_SIZE / largest, (f"largest dimension {largest:.4g} fits no unit; scaled to "
                                     f"{FALLBACK_SIZE} m (pass rescale to choose the size)")


def prepare(files: list[str], rescale: float | None, build_dir: str) -> dict:
    """Read, repair and scale the object's mesh(es); write the visual mesh (see module doc)."""
    meshes = [read_mesh(Path(f)) for f in files]
    mesh = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
    faces = int(len(mesh.faces))
    verts = np.asarray(mesh.vertices)
    finite = verts[np.isfinite(verts).all(axis=1)]
    if len(finite) == 0:
        raise MeshError(f"{files[0]}: no finite vertices")
    try:
        factor, unit_note = unit_scale(float(np.ptp(finite, axis=0).max()), rescale)
    except MeshError as err:
        raise MeshError(f"{files[0]}: {err}") from err
    mesh.apply_scale(factor)
    solid, notes = repair(mesh, files[0])
    if unit_note:
        notes.insert(0, unit_note)
    if rescale is not None:
        solid = solid.scale((float(rescale) / float(max(solid_extents(solid))),) * 3)
    try:
        visual = prepare_visual(solid, None, max_faces=MAX_VISUAL_FACES)
    except MeshError as err:
        raise MeshError(f"{files[0]}: {err}") from err
    np.savez(Path(build_dir) / PREPARED, vertices=visual.vertices, faces=visual.faces)
    return {"faces": faces, "warnings": notes, "convex": nearly_convex(visual),
            "visual_faces": int(len(visual.faces))}


def _load_prepared(build_dir: Path) -> trimesh.Trimesh:
    with np.load(build_dir / PREPARED) as data:
        return trimesh.Trimesh(data["vertices"], data["faces"], process=False)


def decompose(build_dir: str, method: str, seed: int, decomposer: str = DEFAULT_DECOMPOSER,
              convex: bool = False) -> dict:
    """Collision parts by ``method``, then the physical checks; files go to build_dir/method."""
    build = Path(build_dir)
    visual = _load_prepared(build)
    used = method
    if method == "hull" or (method == "coacd" and convex):
        parts = [convex_part(visual.convex_hull.vertices)]
        used = "hull" if method == "hull" else "convex"
    elif method in ("coacd", "coacd-preprocess"):
        fn = resolve(decomposer)
        parts = capped_parts(fn(visual.vertices, visual.faces, seed, method != "coacd"))
    elif method == "voxel-coacd":
        remeshed = manifold_to_trimesh(voxel_remesh(visual))
        parts = capped_parts(resolve(decomposer)(remeshed.vertices, remeshed.faces, seed, False))
    else:
        raise ValueError(f"method={method!r}; valid: {METHODS}")
    parts = [p for p in parts if p is not None]
    if not parts:
        raise MeshError("the decomposition returned no convex part")
    coverage = sum(float(p.volume) for p in parts) / float(visual.volume)
    if coverage < MIN_COVERAGE:
        raise MeshError(f"the parts cover only {coverage:.0%} of the object's volume")
    out = build / method
    out.mkdir(exist_ok=True)
    entry = finish_object(visual, parts, seed, out, ".")
    entry["method"] = used
    return entry


__all__ = ["METHODS", "FIRST_CHOICE", "DEFAULT_DECOMPOSER", "coacd_decomposer", "prepare",
           "decompose", "unit_scale", "resolve"]
