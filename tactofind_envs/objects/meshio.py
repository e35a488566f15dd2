"""Deterministic mesh files and atomic writes for the object set.

The committed set must rebuild byte for byte from its seeds, so meshes are written by our own
small Wavefront OBJ writer (fixed number formatting, no timestamps, no library version strings)
instead of trimesh's exporters, whose output can change between releases. Collision parts share
one OBJ file, one ``o part_NN`` group per convex part. Every file is written to a temporary name
in its target folder and renamed into place (:mod:`tactofind_envs.atomic`), so an interrupted
build never leaves half a file.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import numpy as np

from tactofind_envs.atomic import atomic_write

# 10 micrometres: far below any feature of a 4-20 cm object, and keeps the committed set small.
DECIMALS = 5


def _format_obj(groups: list[tuple[str, np.ndarray, np.ndarray]]) -> str:
    """One OBJ text for named (vertices, faces) groups; faces are 0-based and made 1-based."""
    lines = ["# tactofind object mesh (metres, object frame: origin at the centre of mass)"]
    offset = 0
    fmt = f"v %.{DECIMALS}f %.{DECIMALS}f %.{DECIMALS}f"
    for name, verts, faces in groups:
        verts = np.round(np.asarray(verts, dtype=np.float64), DECIMALS) + 0.0  # no "-0.00000"
        faces = np.asarray(faces, dtype=np.int64)
        lines.append(f"o {name}")
        lines.extend(fmt % tuple(v) for v in verts)  # noqa: UP031
        lines.extend("f %d %d %d" % tuple(f) for f in faces + 1 + offset)  # noqa: UP031
        offset += len(verts)
    return "\n".join(lines) + "\n"


def write_obj(path: Path, groups: list[tuple[str, np.ndarray, np.ndarray]]) -> str:
    """Write groups of (vertices, faces) as one OBJ file atomically; return its sha256."""
    data = _format_obj(groups).encode("ascii")
    atomic_write(path, data)
    return hashlib.sha256(data).hexdigest()


def quantize(verts: np.ndarray) -> np.ndarray:
    """Vertices rounded exactly as the OBJ writer rounds them (so metadata matches the file)."""
    return np.round(np.asarray(verts, dtype=np.float64), DECIMALS) + 0.0


def parse_obj(text: str) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Parse the OBJ subset written by :func:`write_obj` into (name, vertices, faces) groups.

    Face indices are global in OBJ; each returned group has its own 0-based indices.
    """
    groups: list[tuple[str, list, list]] = []
    verts: list[list[float]] = []
    for line in text.splitlines():
        if line.startswith("o "):
            groups.append((line[2:].strip(), [], []))
        elif line.startswith("v "):
            if not groups:
                groups.append(("mesh", [], []))
            groups[-1][1].append(len(verts))
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            groups[-1][2].append([int(tok.split("/")[0]) - 1 for tok in line.split()[1:4]])
    all_verts = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    out = []
    for name, idx, faces in groups:
        start = idx[0] if idx else 0
        v = all_verts[idx] if idx else np.zeros((0, 3))
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3) - start
        out.append((name, v, f))
    return out


@lru_cache(maxsize=512)
def _read_obj_cached(path: str, sha256: str) -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
    groups = parse_obj(Path(path).read_text(encoding="ascii"))
    for _, v, f in groups:
        v.setflags(write=False)
        f.setflags(write=False)
    return tuple(groups)


def read_obj(path: Path, sha256: str = "") -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
    """Read an OBJ written by :func:`write_obj`, memoised by (path, content hash).

    Passing the hash recorded in the catalog makes the memo safe across rebuilds; arrays are
    read-only so callers cannot corrupt the shared copy.
    """
    return _read_obj_cached(str(path), sha256 or str(Path(path).stat().st_mtime_ns))


def file_sha256(path: Path) -> str:
    """Content hash of a file (the key of the user-mesh cache)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
