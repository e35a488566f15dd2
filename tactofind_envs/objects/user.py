"""The user's own meshes: a folder of OBJ/STL/PLY/GLB/OFF files, or one sub-folder per object.

:func:`load_user_set` (what ``object_set=FOLDER`` calls) imports the folder on first use with
:func:`tactofind_envs.objects.importer.import_folder`: every mesh is read, repaired when it is
not watertight, optionally rescaled so its largest dimension equals ``rescale`` metres, and
decomposed in isolated worker processes with a time limit and a fallback chain; the result is
cached (:mod:`tactofind_envs.objects.cache`; location ``$TACTOFIND_CACHE``, else
``$XDG_CACHE_HOME/tactofind``, else ``~/.cache/tactofind``), so a second load costs a JSON read
per object. Files with no usable geometry are refused: :class:`MeshError` names each file and
its reason (``tactofind objects import FOLDER`` writes the same as a report instead).
"""

from __future__ import annotations

import re
from pathlib import Path

from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.objects.cache import cache_root
from tactofind_envs.objects.process import MeshError

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
# Files that may sit beside meshes (materials, textures, notes) and are not objects themselves.
COMPANION_SUFFIXES = (".mtl", ".png", ".jpg", ".jpeg", ".bin", ".md", ".txt", ".json", ".xml")


def _safe_name(stem: str) -> str:
    name = re.sub(r"[^a-z0-9_]+", "_", stem.lower()).strip("_")
    return f"user_{name or 'mesh'}"


def scan(folder: Path) -> tuple[list[tuple[str, list[Path]]], list[tuple[str, Path, str]]]:
    """(objects as (name, mesh files), refusals as (name, path, reason)) of a folder, sorted.

    A folder with no mesh file at all is an error (FileNotFoundError or MeshError).
    """
    folder = Path(folder)
    if folder.is_file():
        return [(_safe_name(folder.stem), [folder])], []
    if not folder.is_dir():
        raise FileNotFoundError(f"object_set={str(folder)!r} is neither a folder nor a mesh file")
    found: list[tuple[str, list[Path]]] = []
    refused: list[tuple[str, Path, str]] = []
    for path in sorted(folder.iterdir()):
        if path.name.startswith("."):
            continue
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
            if files:
                found.append((_safe_name(path.name), files))
            else:
                refused.append((_safe_name(path.name), path,
                                f"{path}: folder holds no mesh file ({', '.join(MESH_SUFFIXES)})"))
        elif path.suffix.lower() in MESH_SUFFIXES:
            found.append((_safe_name(path.stem), [path]))
        elif path.suffix.lower() not in COMPANION_SUFFIXES:
            refused.append((_safe_name(path.stem), path, f"{path}: not a mesh file; valid kinds "
                            f"are {', '.join(MESH_SUFFIXES)}"))
    if not found and not refused:
        raise MeshError(f"{folder}: no mesh files ({', '.join(MESH_SUFFIXES)}) found")
    names: dict[str, int] = {}
    unique = []
    for name, files in found:  # "cup.obj" and "cup.stl" become user_cup and user_cup_1
        n = names.get(name, 0)
        names[name] = n + 1
        unique.append((name if n == 0 else f"{name}_{n}", files))
    return unique, refused


def discover(folder: Path) -> list[tuple[str, list[Path]]]:
    """(object name, mesh files) per object in the folder; MeshError names any other file."""
    objects, refused = scan(folder)
    if refused:
        raise MeshError("; ".join(reason for _, _, reason in refused))
    return objects


def load_user_set(object_set: str | Path, rescale: float | None = None, split: str = "user",
                  progress: bool = True, **import_options) -> list[ObjectAsset]:
    """Assets for every object in the user's folder, importing (once) what is not cached.

    User objects are not split: each gets ``split="user"`` and ``family="user"``; ``split`` is
    accepted for signature symmetry with the committed set and otherwise ignored.
    ``import_options`` (``jobs``, ``timeout``, ``decomposer``) go to ``import_folder``. Raises
    MeshError naming every file that was refused or failed (after importing the others).
    """
    from tactofind_envs.objects.importer import import_folder

    del split
    result = import_folder(object_set, rescale=rescale, progress=progress, **import_options)
    bad = [r for r in result.reports if not r.usable]
    if bad:
        lines = "\n".join(f"  {r.files[0]}: {r.status}: {r.reason}" for r in bad)
        raise MeshError(f"object_set={str(object_set)!r}: {len(bad)} of {len(result.reports)} "
                        f"meshes cannot be used (remove them, or run `tactofind objects import "
                        f"{object_set}` for a report):\n{lines}")
    return result.assets


__all__ = ["load_user_set", "scan", "discover", "cache_root", "MeshError", "MESH_SUFFIXES"]
