"""The objects of a folder of user meshes: which files make which object, and which are refused.

A folder holds OBJ/STL/PLY/GLB/OFF files (one object each) or one sub-folder per object (its
mesh files together); companions (materials, textures, notes) are skipped; anything else is
refused with its reason. Names are made safe and unique (``user_<stem>``).
"""

from __future__ import annotations

import re
from pathlib import Path

from tactofind_envs.objects.errors import MeshError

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


__all__ = ["MESH_SUFFIXES", "COMPANION_SUFFIXES", "scan"]
