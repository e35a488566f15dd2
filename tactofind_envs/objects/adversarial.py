"""Meshes that break naive importers, written to a folder for the tests and the benchmark.

Each builder returns a ``trimesh.Trimesh`` of a roughly 10 cm object (or its unit-scaled twin)
with one defect a user's scanned or exported file may have. :data:`EXPECTED` says what the
importer must make of it: ``"imported"`` (repaired if needed) or ``"refused"`` (no usable
geometry). Nothing here is used by the simulator itself.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from tactofind_envs.extras import import_extra

trimesh = import_extra("trimesh", "objects")


def overlapping_primitives() -> trimesh.Trimesh:
    """A box, a cylinder and a sphere that interpenetrate, concatenated without a union."""
    a = trimesh.creation.box((0.10, 0.04, 0.04))
    b = trimesh.creation.cylinder(0.025, 0.09, sections=32)
    b.apply_translation((0.04, 0.0, 0.02))
    c = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    c.apply_translation((-0.04, 0.0, 0.02))
    return trimesh.util.concatenate([a, b, c])


def open_cylinder() -> trimesh.Trimesh:
    """A cylinder's side wall without its two caps (an open shell)."""
    full = trimesh.creation.cylinder(0.035, 0.10, sections=40)
    normals = np.abs(full.face_normals[:, 2])
    full.update_faces(normals < 0.5)
    full.remove_unreferenced_vertices()
    return full


def flipped_normals() -> trimesh.Trimesh:
    """An L-shaped block with every face wound inward."""
    a = trimesh.creation.box((0.10, 0.03, 0.05))
    a.apply_translation((0.0, -0.035, 0.0))
    b = trimesh.creation.box((0.03, 0.10, 0.05))
    b.apply_translation((-0.035, 0.0, 0.0))
    mesh = trimesh.boolean.union([a, b], engine="manifold")
    mesh.invert()
    return mesh


def mixed_normals() -> trimesh.Trimesh:
    """A capsule with every third face wound the wrong way."""
    mesh = trimesh.creation.capsule(height=0.07, radius=0.03, count=(24, 24))
    faces = mesh.faces.copy()
    faces[::3] = faces[::3, ::-1]
    return trimesh.Trimesh(mesh.vertices, faces, process=False)


def duplicate_degenerate() -> trimesh.Trimesh:
    """A torus section with duplicated faces, zero-area faces and unmerged vertices."""
    mesh = trimesh.creation.torus(0.04, 0.015, major_sections=32, minor_sections=16)
    verts, faces = mesh.vertices, mesh.faces
    degenerate = np.column_stack([faces[:50, 0], faces[:50, 0], faces[:50, 1]])
    faces = np.vstack([faces, faces[:200], degenerate])
    unmerged = verts[faces].reshape(-1, 3)  # every face with its own three vertices
    return trimesh.Trimesh(unmerged, np.arange(len(unmerged)).reshape(-1, 3), process=False)


def dense(faces: int = 200_000) -> trimesh.Trimesh:
    """A bumpy torus with about ``faces`` triangles."""
    minor = 200
    major = max(8, faces // (2 * minor))
    mesh = trimesh.creation.torus(0.04, 0.016, major_sections=major, minor_sections=minor)
    v = mesh.vertices
    angle = np.arctan2(v[:, 1], v[:, 0])
    ring = np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)]) * 0.04
    radial = v - ring
    bump = 1.0 + 0.08 * np.sin(12 * angle)
    return trimesh.Trimesh(ring + radial * bump[:, None], mesh.faces, process=False)


def flat_sheet() -> trimesh.Trimesh:
    """A 10 x 10 cm square sheet of zero thickness (no usable geometry)."""
    return trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]],
                           [[0, 1, 2], [0, 2, 3]], process=False)


def _bracket() -> trimesh.Trimesh:
    a = trimesh.creation.box((0.12, 0.03, 0.04))
    b = trimesh.creation.box((0.03, 0.09, 0.04))
    b.apply_translation((0.045, 0.03, 0.0))
    return trimesh.boolean.union([a, b], engine="manifold")


def millimetres() -> trimesh.Trimesh:
    """A 12 cm bracket written in millimetres."""
    return _bracket().apply_scale(1000.0)


def kilometres() -> trimesh.Trimesh:
    """A 12 cm bracket written in kilometres."""
    return _bracket().apply_scale(1e-3)


BUILDERS: dict[str, Callable[[], trimesh.Trimesh]] = {
    "overlapping_primitives": overlapping_primitives, "open_cylinder": open_cylinder,
    "flipped_normals": flipped_normals, "mixed_normals": mixed_normals,
    "duplicate_degenerate": duplicate_degenerate, "dense_200k": dense,
    "flat_sheet": flat_sheet, "in_millimetres": millimetres, "in_kilometres": kilometres,
}
EXPECTED = {name: "imported" for name in BUILDERS} | {"flat_sheet": "refused"}


def write_adversarial(folder: Path, names=None, suffix: str = ".ply") -> list[Path]:
    """Write the named (default: every) adversarial mesh to ``folder``; return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in names or BUILDERS:
        path = folder / f"{name}{suffix}"
        BUILDERS[name]().export(path)
        paths.append(path)
    return paths


__all__ = ["BUILDERS", "EXPECTED", "write_adversarial"]
