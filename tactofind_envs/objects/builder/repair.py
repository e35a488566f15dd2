"""Reading a user's mesh file and repairing it into one closed solid, or refusing it with a reason.

Scanned and CAD-exported meshes are often not watertight, have flipped or inconsistent normals,
duplicate or zero-area faces, or are several overlapping closed parts concatenated without a
boolean union. :func:`repair` mends each of these, in order, and records what it did:

1. drop non-finite vertices, merge coincident ones, drop zero-area and duplicate faces;
2. refuse geometry that is flat or a line (no thickness: nothing to repair into a solid);
3. close holes: trimesh's small-hole filling, then a fan from the centroid of every remaining
   boundary loop (caps the open end of a tube or a scanned cup without a bottom);
4. make the winding consistent and the normals point outward, per connected body;
5. unite the closed bodies with manifold3d (overlapping primitives become one solid);
6. when the result is still not a closed manifold, rebuild it from voxels (:func:`voxel_remesh`).

Only a file with no usable geometry (empty, unreadable, no triangles, flat, zero volume after
repair) is refused: :class:`MeshError` names the file and the reason.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import ndimage

from tactofind_envs.extras import import_extra
from tactofind_envs.objects.builder.process import manifold_to_trimesh
from tactofind_envs.objects.errors import MeshError

mf = import_extra("manifold3d", "objects")
trimesh = import_extra("trimesh", "objects")

FLAT_RATIO = 1e-4  # thickness / largest dimension below which geometry is a sheet or a line
VOXELS = 56  # cells along the largest dimension of a voxel remesh (about 2 mm at 12 cm)


def read_mesh(path: Path) -> trimesh.Trimesh:
    """All triangles of a mesh file (scenes are flattened); MeshError names the file."""
    path = Path(path)
    if path.stat().st_size == 0:
        raise MeshError(f"{path}: the file is empty")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as err:  # trimesh raises many kinds on corrupt input
        raise MeshError(f"{path}: cannot be read as a mesh ({type(err).__name__}: {err})") from err
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"{path}: contains no triangles (is it a mesh file?)")
    return loaded


def _clean(mesh: trimesh.Trimesh, notes: list[str]) -> trimesh.Trimesh:
    verts = np.asarray(mesh.vertices, np.float64)
    faces = np.asarray(mesh.faces, np.int64)
    finite = np.isfinite(verts).all(axis=1)
    if not finite.all():
        faces = faces[finite[faces].all(axis=1)]
        notes.append(f"dropped {int((~finite).sum())} non-finite vertices")
    mesh = trimesh.Trimesh(verts, faces, process=True)  # merges coincident vertices
    n = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces())
    if len(mesh.faces) < n:
        notes.append(f"dropped {n - len(mesh.faces)} degenerate faces")
    n = len(mesh.faces)
    mesh.update_faces(mesh.unique_faces())
    if len(mesh.faces) < n:
        notes.append(f"dropped {n - len(mesh.faces)} duplicate faces")
    mesh.remove_unreferenced_vertices()
    return mesh


def thickness_ratio(vertices: np.ndarray) -> float:
    """Extent along the thinnest principal axis over the extent along the longest one."""
    pts = np.asarray(vertices, np.float64)
    pts = pts - pts.mean(axis=0)
    _, _, axes = np.linalg.svd(pts[:: max(1, len(pts) // 20000)], full_matrices=False)
    spans = np.ptp(pts @ axes.T, axis=0)
    return float(spans.min() / spans.max()) if spans.max() > 0 else 0.0


def _boundary_loops(faces: np.ndarray) -> list[list[int]]:
    """Closed loops of directed boundary edges (edges used by one face), as vertex lists."""
    edges = np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = edges[counts[inverse.ravel()] == 1]
    nxt: dict[int, list[int]] = {}
    for a, b in boundary:
        nxt.setdefault(int(a), []).append(int(b))
    loops = []
    while nxt:
        start = next(iter(nxt))
        loop, v = [start], start
        while True:
            outs = nxt.get(v)
            if not outs:
                break
            w = outs.pop()
            if not outs:
                del nxt[v]
            if w == start:
                break
            loop.append(w)
            v = w
            if len(loop) > len(boundary):
                break
        if len(loop) >= 3:
            loops.append(loop)
    return loops


def cap_holes(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, int]:
    """Close every boundary loop with a fan from its centroid; returns (mesh, holes capped)."""
    trimesh.repair.fix_winding(mesh)
    faces = np.asarray(mesh.faces, np.int64)
    loops = _boundary_loops(faces)
    if not loops:
        return mesh, 0
    verts = [np.asarray(mesh.vertices, np.float64)]
    new_faces = [faces]
    count = len(verts[0])
    for loop in loops:
        ring = np.asarray(loop)
        verts.append(mesh.vertices[ring].mean(axis=0, keepdims=True))
        # boundary edges run a->b in their face, so the cap runs b->a
        new_faces.append(np.column_stack([np.roll(ring, -1), ring, np.full(len(ring), count)]))
        count += 1
    capped = trimesh.Trimesh(np.vstack(verts), np.vstack(new_faces), process=True)
    return capped, len(loops)


def voxel_remesh(mesh: trimesh.Trimesh, voxels: int = VOXELS) -> mf.Manifold:
    """A closed solid rebuilt from the mesh's filled voxel occupancy (a level set of it).

    Works on anything with a surface: self-intersecting, open or non-manifold meshes. The
    surface is voxelised at ``largest dimension / voxels``, its inside filled, and a signed
    distance on that grid (positive inside) is turned into a manifold by manifold3d.
    """
    pitch = float(max(mesh.extents)) / voxels
    grid = mesh.voxelized(pitch).fill()
    occupied = np.pad(np.asarray(grid.matrix, bool), 2)
    sdf = (ndimage.distance_transform_edt(occupied)
           - ndimage.distance_transform_edt(~occupied)) * pitch
    sdf = ndimage.gaussian_filter(sdf, 0.6)
    origin = np.asarray(grid.transform[:3, 3], np.float64) - 2 * pitch  # centre of cell 0
    shape = np.asarray(sdf.shape) - 1
    flat = sdf.ravel().tolist()
    sy, sz = sdf.shape[1] * sdf.shape[2], sdf.shape[2]

    def field(x: float, y: float, z: float) -> float:
        # trilinear interpolation of the grid, -pitch outside it
        fx, fy, fz = (x - origin[0]) / pitch, (y - origin[1]) / pitch, (z - origin[2]) / pitch
        if not (0 <= fx < shape[0] and 0 <= fy < shape[1] and 0 <= fz < shape[2]):
            return -pitch
        i, j, k = int(fx), int(fy), int(fz)
        dx, dy, dz = fx - i, fy - j, fz - k
        b = i * sy + j * sz + k
        c00 = flat[b] * (1 - dx) + flat[b + sy] * dx
        c01 = flat[b + 1] * (1 - dx) + flat[b + sy + 1] * dx
        c10 = flat[b + sz] * (1 - dx) + flat[b + sy + sz] * dx
        c11 = flat[b + sz + 1] * (1 - dx) + flat[b + sy + sz + 1] * dx
        return (c00 * (1 - dy) + c10 * dy) * (1 - dz) + (c01 * (1 - dy) + c11 * dy) * dz

    hi = origin + shape * pitch
    solid = mf.Manifold.level_set(field, [*origin.tolist(), *hi.tolist()], pitch)
    if solid.status() != mf.Error.NoError or solid.is_empty() or solid.volume() <= 0:
        raise MeshError("no closed solid could be rebuilt from its voxels")
    return solid.simplify(pitch / 8)


def _as_manifold(mesh: trimesh.Trimesh) -> mf.Manifold | None:
    solid = mf.Manifold(mf.Mesh(np.asarray(mesh.vertices, np.float32),
                                np.asarray(mesh.faces, np.uint32)))
    if solid.status() != mf.Error.NoError or solid.is_empty() or solid.volume() <= 0:
        return None
    return solid


def _unite(mesh: trimesh.Trimesh, notes: list[str]) -> mf.Manifold | None:
    """The union of the mesh's closed bodies (each wound outward), or None if one is open."""
    bodies = mesh.split(only_watertight=False) if mesh.body_count > 1 else [mesh]
    solids = []
    for body in bodies:
        if not body.is_watertight:
            return None
        trimesh.repair.fix_normals(body)
        if body.volume < 0:
            body.invert()
        solid = _as_manifold(body)
        if solid is None:
            if abs(body.volume) < 1e-15:
                continue  # a degenerate sliver: nothing to keep
            return None
        solids.append(solid)
    if not solids:
        return None
    if len(solids) > 1:
        notes.append(f"united {len(solids)} closed parts")
        return mf.Manifold.batch_boolean(solids, mf.OpType.Add)
    return solids[0]


def repair(mesh: trimesh.Trimesh, name: str) -> tuple[mf.Manifold, list[str]]:
    """One closed solid from any triangle soup (see module docstring); (solid, notes).

    ``name`` (the file) prefixes every MeshError.
    """
    notes: list[str] = []
    mesh = _clean(mesh, notes)
    if len(mesh.faces) == 0:
        raise MeshError(f"{name}: no triangles left after removing degenerate faces")
    if thickness_ratio(mesh.vertices) < FLAT_RATIO:
        raise MeshError(f"{name}: the geometry is flat (a sheet or a line) and encloses no "
                        "volume")
    if not mesh.is_winding_consistent:
        notes.append("fixed inconsistent winding")
    if not mesh.is_watertight:
        before = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        if len(mesh.faces) > before:
            notes.append(f"filled small holes with {len(mesh.faces) - before} faces")
        mesh, capped = cap_holes(mesh)
        if capped:
            notes.append(f"closed {capped} open boundary loop(s)")
    if mesh.is_watertight and mesh.is_winding_consistent and mesh.volume < 0:
        notes.append("flipped inverted normals")
    solid = _unite(mesh, notes) if mesh.is_watertight else None
    if solid is None:
        try:
            solid = voxel_remesh(mesh)
        except MeshError as err:
            raise MeshError(f"{name}: {err}") from err
        notes.append("rebuilt from voxels (not a closed manifold after hole filling)")
    if solid.is_empty() or solid.volume() <= 1e-12 * float(max(mesh.extents)) ** 3:
        raise MeshError(f"{name}: the mesh encloses no volume after repair")
    return solid, notes


def solid_extents(solid: mf.Manifold) -> np.ndarray:
    box = solid.bounding_box()
    return np.asarray(box[3:]) - np.asarray(box[:3])


__all__ = ["read_mesh", "repair", "voxel_remesh", "cap_holes", "thickness_ratio",
           "manifold_to_trimesh"]
