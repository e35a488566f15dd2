"""The committed object set as the simulator loads it: ``meshes/catalog.json`` into assets.

The catalog lists every object with its split (``train``, ``val``, ``test``), mass, inertia,
stable poses and the content hashes of its two OBJ files; :func:`committed_assets` reads it once
per file version. ``tactofind objects build`` writes it (:mod:`tactofind_envs.objects.builder.plan`).
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path

from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.splits import SPLIT_ROLES, SPLITS  # noqa: F401  (their home)

CATALOG_VERSION = 1


def default_root() -> Path:
    """The meshes folder, as :func:`tactofind_envs.paths.meshes_dir` finds it.

    ``TACTOFIND_MESHES`` overrides it (for building into a scratch folder); before the first
    build, when no catalog exists anywhere, it is the source checkout's ``meshes/``.
    """
    if os.environ.get("TACTOFIND_MESHES"):
        return Path(os.environ["TACTOFIND_MESHES"])
    from tactofind_envs.paths import meshes_dir

    try:
        return meshes_dir()
    except FileNotFoundError:
        return Path(__file__).resolve().parents[2] / "meshes"


def read_catalog(root: Path | None = None) -> dict:
    """The parsed catalog; a missing file says how to build it."""
    path = Path(root or default_root()) / "catalog.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: run `tactofind objects build` to create it")
    return json.loads(path.read_text())


@lru_cache(maxsize=16)
def _assets(root: str, mtime_ns: int, size: int) -> tuple[ObjectAsset, ...]:
    """All assets of a catalog, memoised per file version (assets are immutable)."""
    del mtime_ns, size  # part of the key only: a rebuilt catalog is read again
    return tuple(ObjectAsset.from_entry(e, Path(root)) for e in read_catalog(root)["objects"])


def committed_assets(split: str | None = None, root: Path | None = None) -> list[ObjectAsset]:
    """Assets of the committed set, optionally of one split, in catalog order."""
    if split is not None and split not in SPLITS:
        raise ValueError(f"object_split={split!r} is not valid; choose one of {SPLITS}")
    root = Path(root or default_root())
    path = root / "catalog.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: run `tactofind objects build` to create it")
    stat = path.stat()
    every = _assets(str(root), stat.st_mtime_ns, stat.st_size)
    return [a for a in every if split in (None, a.split)]
