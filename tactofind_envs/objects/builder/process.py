"""Turn one watertight solid into an object asset: frame, visual mesh, convex parts, metadata.

Steps, in order (every one deterministic, so the same input gives byte-identical files):
1. scale into the paper's size range (largest dimension 8-20 cm, at most 16 cm across, 20 cm
   tall) when the caller asks for it, and move the origin to the centre of mass;
2. a decimated visual mesh (manifold3d's ``simplify``, which keeps it watertight);
3. collision parts: the convex hull alone when the solid is nearly convex, otherwise coacd with a
   fixed seed and at most ``MAX_PARTS`` parts, each capped at ``MAX_PART_VERTS`` vertices by
   farthest-point sampling of its hull (a subset of the hull, so parts never grow);
4. mass and inertia from trimesh at a density in 400-600 kg/m^3 chosen so the mass is in
   0.05-0.6 kg, like the paper's light household items;
5. stable poses from trimesh on the collision hull, merged when they rest on nearly the same
   side (neighbouring facets of a curved flank), kept only if the object, dropped in MuJoCo in
   that pose, lands and stays (:func:`tactofind_envs.objects.builder.settle.settle`).
"""

from __future__ import annotations

import colorsys
from pathlib import Path

import mujoco
import numpy as np

from tactofind_envs.extras import import_extra
from tactofind_envs.objects.asset import object_spec
from tactofind_envs.objects.builder.settle import settle
from tactofind_envs.objects.errors import MeshError
from tactofind_envs.objects.meshio import quantize, write_obj

mf = import_extra("manifold3d", "objects")
trimesh = import_extra("trimesh", "objects")

MAX_PARTS = 8
MAX_PART_VERTS = 64
CONVEX_RATIO = 0.97  # volume / hull volume above which one hull is the collision shape
COACD = dict(threshold=0.08, max_convex_hull=MAX_PARTS, resolution=1000, mcts_iterations=60,
             mcts_nodes=20, preprocess_mode="off", max_ch_vertex=MAX_PART_VERTS)
VISUAL_TOLERANCE = 2e-4  # m: visual mesh within 0.2 mm of the generated surface
MASS_RANGE = (0.05, 0.6)
DENSITY_RANGE = (400.0, 600.0)
MIN_POSE_PROBABILITY = 0.03
MAX_POSES = 6
SAME_POSE_ANGLE = 0.45  # rad: poses whose down directions differ less are merged


def manifold_to_trimesh(solid: mf.Manifold) -> trimesh.Trimesh:
    mesh = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties, np.float64)[:, :3],
                           np.asarray(mesh.tri_verts, np.int64), process=False)


def fit_scale(extents: np.ndarray, volume: float) -> float:
    """Uniform scale that brings a generated object into the paper's size and mass range.

    First the volume (so a density in DENSITY_RANGE gives a mass in MASS_RANGE), then the size
    limits, which win: largest dimension >= 8 cm, at most 16 cm across and 20 cm tall.
    """
    across, tall, largest = max(extents[0], extents[1]), extents[2], max(extents)
    v_lo, v_hi = MASS_RANGE[0] / DENSITY_RANGE[1], MASS_RANGE[1] / DENSITY_RANGE[0]
    scale = float(np.clip(volume, v_lo * 1.05, v_hi * 0.95) / volume) ** (1 / 3)
    scale = max(scale, 0.08 / largest)
    scale = min(scale, 0.16 / across, 0.20 / tall)
    return float(scale)


def _fps(points: np.ndarray, k: int) -> np.ndarray:
    """Deterministic farthest-point sample of k points, starting from the lowest-index extreme."""
    chosen = [int(np.argmax(np.linalg.norm(points - points.mean(0), axis=1)))]
    dist = np.linalg.norm(points - points[chosen[0]], axis=1)
    for _ in range(k - 1):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(points - points[nxt], axis=1))
    return points[sorted(chosen)]


def convex_part(points: np.ndarray) -> trimesh.Trimesh | None:
    """Convex hull of points, capped at MAX_PART_VERTS vertices; None if degenerate."""
    try:
        hull = trimesh.convex.convex_hull(quantize(points))
        if len(hull.vertices) > MAX_PART_VERTS:
            hull = trimesh.convex.convex_hull(_fps(np.asarray(hull.vertices), MAX_PART_VERTS))
    except Exception:  # qhull fails on flat or tiny parts
        return None
    if hull.volume < 1e-9:
        return None
    return trimesh.Trimesh(quantize(hull.vertices), hull.faces, process=False)


def nearly_convex(mesh: trimesh.Trimesh) -> bool:
    """True when one convex hull is the collision shape (volume / hull volume > CONVEX_RATIO)."""
    return bool(mesh.volume / mesh.convex_hull.volume > CONVEX_RATIO)


def coacd_raw(vertices: np.ndarray, faces: np.ndarray, seed: int,
              preprocess: bool = False) -> list[np.ndarray]:
    """coacd's parts (vertex arrays) with the set's settings; ``preprocess`` turns on coacd's
    own manifold preprocessing (slower, more forgiving of self-intersections).

    coacd is imported here, not with the module: its OpenMP runtime reads OMP_NUM_THREADS when
    it loads, which an isolated worker sets first (see tactofind_envs.objects.builder.isolate)."""
    coacd = import_extra("coacd", "objects")

    coacd.set_log_level("error")
    options = dict(COACD, preprocess_mode="on" if preprocess else "off")
    raw = coacd.run_coacd(coacd.Mesh(np.asarray(vertices, np.float64),
                                     np.asarray(faces, np.int64)),
                          seed=int(seed) % (2**31), **options)
    return [np.asarray(v) for v, _ in raw]


def capped_parts(raw: list[np.ndarray]) -> list[trimesh.Trimesh]:
    """Convex parts (each capped at MAX_PART_VERTS) of raw part vertices, in a tidy order."""
    parts = [p for p in (convex_part(np.asarray(v)) for v in raw) if p is not None]
    # coacd returns parts in a stable order for a fixed seed; sort anyway for tidy files.
    parts.sort(key=lambda p: tuple(np.round(p.centroid, 4)))
    return parts


def decompose(mesh: trimesh.Trimesh, seed: int) -> list[trimesh.Trimesh]:
    """Convex collision parts of a watertight mesh (see module docstring, step 3)."""
    hull = mesh.convex_hull
    if mesh.volume / hull.volume > CONVEX_RATIO:
        return [convex_part(hull.vertices)]
    parts = capped_parts(coacd_raw(mesh.vertices, mesh.faces, seed))
    return parts or [convex_part(hull.vertices)]


def _density(volume: float, rng: np.random.Generator) -> float:
    d = float(rng.uniform(*DENSITY_RANGE))
    return float(np.clip(d, MASS_RANGE[0] / volume, MASS_RANGE[1] / volume))


def _rgba(rng: np.random.Generator) -> list[float]:
    r, g, b = colorsys.hsv_to_rgb(float(rng.uniform()), float(rng.uniform(0.35, 0.75)),
                                  float(rng.uniform(0.6, 0.95)))
    return [round(r, 3), round(g, 3), round(b, 3), 1.0]


def _mat2quat(rot: np.ndarray) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot, np.float64).ravel())
    return (q if q[0] >= 0 else -q).tolist()


def stable_poses(collision_verts: np.ndarray, visual_verts: np.ndarray, spec_fn) -> list[dict]:
    """Poses from trimesh on the collision hull, checked by dropping the object in MuJoCo."""
    hull = trimesh.convex.convex_hull(collision_verts)
    transforms, probs = trimesh.poses.compute_stable_poses(hull, center_mass=np.zeros(3))
    every = np.vstack([collision_verts, visual_verts])
    merged: list[list] = []  # [transform, probability, down direction in the object frame]
    for tf, prob in zip(transforms, probs, strict=True):
        down = -tf[2, :3]  # the world's -z seen from the object frame
        for m in merged:
            if float(np.dot(m[2], down)) > np.cos(SAME_POSE_ANGLE):
                m[1] += float(prob)
                break
        else:
            merged.append([tf, float(prob), down])
    merged.sort(key=lambda m: -m[1])
    poses = []
    for tf, prob, _ in merged:
        if prob < MIN_POSE_PROBABILITY or len(poses) >= MAX_POSES:
            continue
        quat = np.round(_mat2quat(tf[:3, :3]), 8)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat / np.linalg.norm(quat))
        rotated = every @ rot.reshape(3, 3).T
        z = -float((collision_verts @ rot.reshape(3, 3).T)[:, 2].min())
        if not settle(spec_fn(), quat, z).rests():
            continue
        poses.append({"quat": [float(x) for x in quat], "z": round(z, 6),
                      "probability": float(prob),
                      "radius_xy": round(float(np.linalg.norm(rotated[:, :2], axis=1).max()), 6),
                      "height": round(float(rotated[:, 2].max()) + z, 6)})
    total = sum(p["probability"] for p in poses)
    for p in poses:
        p["probability"] = round(p["probability"] / total, 6)
    poses.sort(key=lambda p: -p["probability"])
    return poses


def prepare_visual(solid: mf.Manifold, rescale: str | float | None = "fit",
                   max_faces: int | None = None) -> trimesh.Trimesh:
    """Steps 1-2: the scaled visual mesh, origin at its centre of mass, simplified.

    ``max_faces`` (user meshes) doubles the simplification tolerance until the visual mesh has
    at most that many faces; the generated set never reaches it.
    """
    lo, hi = solid.bounding_box()[:3], solid.bounding_box()[3:]
    extents = np.asarray(hi) - np.asarray(lo)
    if rescale == "fit":
        solid = solid.scale((fit_scale(extents, solid.volume()),) * 3)
    elif rescale is not None:
        solid = solid.scale((float(rescale) / float(max(extents)),) * 3)
    com = manifold_to_trimesh(solid).center_mass
    solid = solid.translate(tuple(-com))
    simplified, tolerance = solid.simplify(VISUAL_TOLERANCE), VISUAL_TOLERANCE
    while max_faces is not None and simplified.num_tri() > max_faces and tolerance < 0.01:
        tolerance *= 2.0
        simplified = solid.simplify(tolerance)
    visual = manifold_to_trimesh(simplified)
    visual.apply_translation(-visual.center_mass)  # simplification moved the centre of mass
    visual = trimesh.Trimesh(quantize(visual.vertices), visual.faces, process=False)
    if not visual.is_watertight or visual.volume <= 0:
        raise MeshError("mesh is not watertight with positive volume after processing")
    return visual


def finish_object(visual: trimesh.Trimesh, parts: list[trimesh.Trimesh], seed: int,
                  out_dir: Path, rel_dir: str, body: trimesh.Trimesh | None = None) -> dict:
    """Steps 4-5 and the files: mass, inertia, checked stable poses; return the entry.

    ``body`` (default: the visual mesh) is the solid whose volume gives mass and inertia.
    Raises MeshError when the object fails a physical check (no pose in which it rests).
    """
    rng = np.random.default_rng([int(seed), 7])
    body = visual if body is None else body.copy()
    volume = float(body.volume)
    if not np.isfinite(volume) or volume <= 0:
        raise MeshError("the solid encloses no volume")
    density = _density(volume, rng)
    body.density = density
    mass = float(body.mass)
    if not MASS_RANGE[0] * 0.999 <= mass <= MASS_RANGE[1] * 1.001:
        raise MeshError(f"mass {mass:.4g} kg is outside {MASS_RANGE} kg")
    inertia = body.moment_inertia
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
            inertia[1, 2]]
    com_q = [round(float(x), 7) for x in body.center_mass]
    full = [float(f"{x:.6e}") for x in full]
    rgba = _rgba(rng)
    part_verts = [np.asarray(p.vertices) for p in parts]

    def spec_fn():
        return object_spec(visual.vertices, visual.faces, part_verts, mass, com_q, full, rgba)

    poses = stable_poses(np.vstack(part_verts), np.asarray(visual.vertices), spec_fn)
    if not poses:
        raise MeshError("the object rests in none of its trimesh stable poses")
    out_dir = Path(out_dir)
    vis_sha = write_obj(out_dir / "visual.obj", [("visual", visual.vertices, visual.faces)])
    col_sha = write_obj(out_dir / "collision.obj",
                        [(f"part_{i:02d}", p.vertices, p.faces) for i, p in enumerate(parts)])
    return {
        "mass": round(mass, 6), "volume": float(f"{volume:.6e}"), "density": round(density, 3),
        "extents": [round(float(x), 6) for x in visual.extents], "com": com_q, "inertia": full,
        "rgba": rgba, "num_parts": len(parts),
        "part_vertices": [len(p.vertices) for p in parts], "visual_faces": len(visual.faces),
        "stable_poses": poses,
        "files": {"visual": {"path": f"{rel_dir}/visual.obj", "sha256": vis_sha},
                  "collision": {"path": f"{rel_dir}/collision.obj", "sha256": col_sha}},
    }


def process_solid(solid: mf.Manifold, out_dir: Path, rel_dir: str, seed: int,
                  rescale: str | float | None = "fit") -> dict:
    """Write ``visual.obj`` and ``collision.obj`` into ``out_dir``; return the catalog entry.

    ``rescale``: ``"fit"`` (generated objects: into the size range), a float (scale so the
    largest dimension equals it, in m) or None (keep the size). Raises MeshError when the solid
    cannot make an object (for example, no pose in which it rests). User meshes take the same
    steps one by one in isolated workers (:mod:`tactofind_envs.objects.builder.stages`).
    """
    visual = prepare_visual(solid, rescale)
    return finish_object(visual, decompose(visual, seed), seed, out_dir, rel_dir)
