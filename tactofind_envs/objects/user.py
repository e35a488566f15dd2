"""The user's own meshes: a folder of OBJ/STL/PLY/GLB files, or one sub-folder per object.

Each object is loaded with trimesh, repaired if it is not watertight (merge vertices, fix
winding and normals, fill holes), optionally rescaled so its largest dimension equals
``rescale`` metres, and processed like the generated set (convex decomposition, visual mesh,
mass, checked stable poses). The result is cached in ``objects/`` under the suite's user cache
(``$TACTOFIND_CACHE``, else ``$XDG_CACHE_HOME/tactofind``, else ``~/.cache/tactofind``; see
:func:`tactofind_envs.paths.cache_dir`) in a folder keyed by the content hash of the mesh
file(s) and the rescale, so a second load costs a JSON read. Each object is built in a
temporary folder that is renamed into place only when complete: a failed or interrupted build
leaves the cache as it was.
Problems raise :class:`MeshError` naming the file and what is wrong.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import trimesh
from tqdm import tqdm

from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.objects.meshio import atomic_write_bytes, file_sha256
from tactofind_envs.objects.process import MeshError, process_solid, trimesh_to_manifold

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
# Files that may sit beside meshes (materials, textures, notes) and are not objects themselves.
COMPANION_SUFFIXES = (".mtl", ".png", ".jpg", ".jpeg", ".bin", ".md", ".txt", ".json", ".xml")
CACHE_VERSION = "v1"


def cache_root() -> Path:
    """Where decomposed user meshes are cached: ``objects/`` in the suite's user cache."""
    from tactofind_envs.paths import cache_dir

    return cache_dir() / "objects"


def _safe_name(stem: str) -> str:
    name = re.sub(r"[^a-z0-9_]+", "_", stem.lower()).strip("_")
    return f"user_{name or 'mesh'}"


def discover(folder: Path) -> list[tuple[str, list[Path]]]:
    """(object name, mesh files) per object in the folder, in sorted order."""
    folder = Path(folder)
    if folder.is_file():
        return [(_safe_name(folder.stem), [folder])]
    if not folder.is_dir():
        raise FileNotFoundError(f"object_set={str(folder)!r} is neither a folder nor a mesh file")
    found: list[tuple[str, list[Path]]] = []
    for path in sorted(folder.iterdir()):
        if path.name.startswith("."):
            continue
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
            if not files:
                raise MeshError(f"{path}: folder holds no mesh file ({', '.join(MESH_SUFFIXES)})")
            found.append((_safe_name(path.name), files))
        elif path.suffix.lower() in MESH_SUFFIXES:
            found.append((_safe_name(path.stem), [path]))
        elif path.suffix.lower() not in COMPANION_SUFFIXES:
            raise MeshError(f"{path}: not a mesh file; valid kinds are {', '.join(MESH_SUFFIXES)}")
    if not found:
        raise MeshError(f"{folder}: no mesh files ({', '.join(MESH_SUFFIXES)}) found")
    names: dict[str, int] = {}
    unique = []
    for name, files in found:  # "cup.obj" and "cup.stl" become user_cup and user_cup_1
        n = names.get(name, 0)
        names[name] = n + 1
        unique.append((name if n == 0 else f"{name}_{n}", files))
    return unique


def load_mesh(path: Path) -> trimesh.Trimesh:
    """One watertight mesh from a file, repaired if needed; MeshError names the file."""
    path = Path(path)
    if path.stat().st_size == 0:
        raise MeshError(f"{path}: the file is empty")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as err:  # trimesh raises many kinds on corrupt input
        raise MeshError(f"{path}: cannot be read as a mesh ({type(err).__name__}: {err})") from err
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"{path}: contains no triangles (is it a mesh file?)")
    mesh = loaded
    if not mesh.is_watertight:
        mesh.merge_vertices()
        trimesh.repair.fix_winding(mesh)
        trimesh.repair.fill_holes(mesh)
        trimesh.repair.fix_normals(mesh)
    if not mesh.is_watertight:
        raise MeshError(f"{path}: the mesh is not watertight, even after repair (close its holes)")
    if mesh.volume < 0:
        mesh.invert()
    if mesh.volume <= 0:
        raise MeshError(f"{path}: the mesh encloses no volume")
    return mesh


def _object_key(files: list[Path], rescale: float | None) -> str:
    h = hashlib.sha256(CACHE_VERSION.encode())
    for f in files:
        h.update(file_sha256(f).encode())
    h.update(repr(None if rescale is None else round(float(rescale), 6)).encode())
    return h.hexdigest()[:24]


def build_user_object(files: list[Path], rescale: float | None, target: Path) -> dict:
    """Decompose one user object into ``target`` (a new folder) atomically; return its entry."""
    mesh = trimesh.util.concatenate([load_mesh(f) for f in files]) if len(files) > 1 \
        else load_mesh(files[0])
    largest = float(max(mesh.extents))
    if rescale is None and not 0.005 <= largest <= 1.0:
        raise MeshError(f"{files[0]}: largest dimension {largest:g} is not a plausible size in "
                        "metres; pass rescale=<target size in m>")
    try:
        solid = trimesh_to_manifold(mesh)
    except MeshError as err:
        raise MeshError(f"{files[0]}: {err}") from err
    root = target.parent
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=root))
    try:
        seed = int(target.name[:8], 16)
        try:
            entry = process_solid(solid, tmp, ".", seed, rescale=rescale)
        except MeshError as err:
            raise MeshError(f"{files[0]}: {err}") from err
        entry.update({"seed": seed, "source": str(files[0])})
        atomic_write_bytes(tmp / "entry.json", json.dumps(entry, indent=1, sort_keys=True).encode())
        try:
            os.rename(tmp, target)
        except OSError:  # another process finished the same object first: keep theirs
            if not (target / "entry.json").exists():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return entry


def load_user_set(object_set: str | Path, rescale: float | None = None, split: str = "user",
                  progress: bool = True) -> list[ObjectAsset]:
    """Assets for every object in the user's folder, decomposing (once) what is not cached.

    User objects are not split: each gets ``split="user"`` and ``family="user"``; ``split`` is
    accepted for signature symmetry with the committed set and otherwise ignored.
    """
    del split
    if rescale is not None and not 0.005 <= float(rescale) <= 1.0:
        raise ValueError(f"rescale={rescale!r}: give the target size in metres (0.005-1.0)")
    objects = discover(Path(object_set))
    assets = []
    todo = [(n, f, cache_root() / _object_key(f, rescale)) for n, f in objects]
    missing = [t for t in todo if not (t[2] / "entry.json").exists()]
    bar = tqdm(total=len(missing), desc="decomposing user meshes", unit="obj",
               disable=not progress or not missing)
    for name, files, target in todo:
        if not (target / "entry.json").exists():
            build_user_object(files, rescale, target)
            bar.update()
        entry = json.loads((target / "entry.json").read_text())
        entry.update({"name": name, "family": "user", "split": "user"})
        assets.append(ObjectAsset.from_entry(entry, target))
    bar.close()
    return assets


__all__ = ["load_user_set", "load_mesh", "discover", "cache_root", "MeshError"]
