"""Procedural generators for household-like rigid objects, one function per family.

Each generator takes a numpy ``Generator`` and a *band* (``"train"``, ``"val"`` or ``"test"``) and
returns a watertight :class:`manifold3d.Manifold` in metres, z up, resting roughly on z = 0, plus
the parameters it drew. The band selects a sub-range of the family's *primary* parameter (see
:func:`banded`): train objects draw from the lower 70 % of its range, val from the next 15 %,
test from the top 15 %, so val and test shapes are novel rather than re-draws of train shapes.
Manifold3d builds every solid (revolve, extrude, hull, booleans), which keeps all meshes
manifold by construction. Sizes follow the paper's household items: about 8-16 cm across,
4-20 cm tall.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from tactofind_envs.extras import import_extra

mf = import_extra("manifold3d", "objects")

SEGMENTS = 40  # circular resolution of revolved shapes (visual mesh; collision is decomposed)
BANDS = {"train": (0.0, 0.70), "val": (0.70, 0.85), "test": (0.85, 1.0)}


def banded(rng: np.random.Generator, band: str, lo: float, hi: float) -> float:
    """Draw the family's primary parameter from the band's sub-range of [lo, hi]."""
    a, b = BANDS[band]
    return float(lo + (hi - lo) * rng.uniform(a, b))


def _ccw(points: np.ndarray) -> np.ndarray:
    """Points of a simple polygon in counter-clockwise order (manifold's positive fill rule)."""
    x, y = points[:, 0], points[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return points if area > 0 else points[::-1]


def revolve(profile_rz: np.ndarray, segments: int = SEGMENTS) -> mf.Manifold:
    """Solid of revolution about z of a closed (r, z) profile polygon with r >= 0."""
    section = mf.CrossSection([_ccw(np.asarray(profile_rz, dtype=np.float64))])
    return mf.Manifold.revolve(section, segments)


def extrude(polygon_xy: np.ndarray, height: float) -> mf.Manifold:
    """Prism of a simple polygon extruded from z = 0 to z = height."""
    section = mf.CrossSection([_ccw(np.asarray(polygon_xy, dtype=np.float64))])
    return mf.Manifold.extrude(section, height)


def torus(major: float, minor: float, segments: int = SEGMENTS) -> mf.Manifold:
    """Torus about the z axis centred at the origin."""
    circle = mf.CrossSection.circle(minor, 16).translate((major, 0.0))
    return mf.Manifold.revolve(circle, segments)


def _smooth_profile(z: np.ndarray, r: np.ndarray, base_chamfer: float) -> np.ndarray:
    """Close an outer radius curve r(z) into a revolvable profile with a chamfered foot."""
    pts = [(0.0, 0.0), (r[0] - base_chamfer, 0.0)]
    pts += [(ri, zi) for ri, zi in zip(r, z, strict=True) if zi >= base_chamfer]
    pts.append((0.0, z[-1]))
    return np.asarray(pts)


# --- families -------------------------------------------------------------------------------


def bottle(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Bottles and vases: a solid revolved profile (body, shoulder, neck; or a wavy vase)."""
    height = rng.uniform(0.10, 0.20)
    radius = rng.uniform(0.035, 0.06)
    z = np.linspace(0.0, height, 22)
    if rng.uniform() < 0.5:  # bottle: body -> cosine shoulder -> neck
        neck = banded(rng, band, 0.25, 0.85) * radius
        z_sh, z_neck = rng.uniform(0.5, 0.7) * height, rng.uniform(0.78, 0.88) * height
        t = np.clip((z - z_sh) / (z_neck - z_sh), 0.0, 1.0)
        r = radius + (neck - radius) * 0.5 * (1 - np.cos(np.pi * t))
        kind = "bottle"
    else:  # vase: radius modulated by a low-frequency wave
        neck = banded(rng, band, 0.25, 0.85) * radius
        freq, phase = rng.uniform(0.6, 1.3), rng.uniform(0, 2 * np.pi)
        wave = np.sin(2 * np.pi * freq * z / height + phase)
        r = radius * (0.8 + 0.2 * wave) + (neck - radius) * (z / height) ** 2
        kind = "vase"
    r = np.maximum(r, 0.012)
    solid = revolve(_smooth_profile(z, r, 0.003))
    return solid, {"kind": kind, "height": height, "radius": radius, "neck": neck}


def _cup_solids(rng, band, height, r_base, flare, wall):
    """Outer and inner (cavity) solids of a cup-like vessel with a power-law flank."""
    r_top = r_base * flare
    power = rng.uniform(0.5, 1.5)
    z = np.linspace(0.0, height, 14)
    r_out = r_base + (r_top - r_base) * (z / height) ** power
    outer = revolve(_smooth_profile(z, r_out, 0.002))
    base = rng.uniform(0.006, 0.010)
    zi = np.linspace(base, height + 0.01, 14)
    r_in = r_base + (r_top - r_base) * (np.clip(zi, 0, height) / height) ** power - wall
    inner = revolve(np.vstack([[0.0, base], np.column_stack([r_in, zi]), [0.0, zi[-1]]]))
    return outer, inner, {"r_top": r_top, "power": power, "base": base}


def cup(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Cups and bowls: a hollow revolved vessel; the primary parameter is the flare."""
    flare = banded(rng, band, 1.0, 1.9)
    if rng.uniform() < 0.5:
        kind, height, r_base = "cup", rng.uniform(0.07, 0.12), rng.uniform(0.032, 0.045)
    else:
        kind, height, r_base = "bowl", rng.uniform(0.045, 0.07), rng.uniform(0.035, 0.045)
        flare = 1.2 + 0.5 * flare  # bowls open wide
    wall = rng.uniform(0.005, 0.008)
    outer, inner, extra = _cup_solids(rng, band, height, r_base, flare, wall)
    return outer - inner, {"kind": kind, "height": height, "r_base": r_base, "flare": flare,
                           "wall": wall, **extra}


def mug(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Mugs: a near-cylindrical cup with a torus-section handle on its side."""
    height, r_base = rng.uniform(0.07, 0.11), rng.uniform(0.032, 0.045)
    flare, wall = rng.uniform(1.0, 1.15), rng.uniform(0.005, 0.007)
    outer, inner, extra = _cup_solids(rng, band, height, r_base, flare, wall)
    grip = banded(rng, band, 0.18, 0.42) * height  # handle's major radius
    minor = rng.uniform(0.006, 0.009)
    handle = torus(grip, minor).rotate((90.0, 0.0, 0.0))
    x = r_base * (1 + flare) / 2 + grip * 0.55
    handle = handle.translate((x, 0.0, height * rng.uniform(0.45, 0.55)))
    body = (outer + handle) - inner
    return body, {"height": height, "r_base": r_base, "flare": flare, "grip": grip,
                  "minor": minor, "wall": wall, **extra}


def prism(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Extruded regular or irregular polygons and stars; primary parameter: height / width."""
    radius = rng.uniform(0.045, 0.075)
    height = banded(rng, band, 0.3, 1.4) * 2 * radius
    height = float(np.clip(height, 0.03, 0.18))
    if rng.uniform() < 0.5:
        n, kind = int(rng.integers(4, 8)), "star"
        inner = rng.uniform(0.45, 0.75)
        ang = np.arange(2 * n) * np.pi / n
        rad = np.where(np.arange(2 * n) % 2 == 0, radius, radius * inner)
    else:
        n, kind = int(rng.integers(3, 9)), "polygon"
        ang = np.sort(rng.uniform(0, 2 * np.pi / n, n) * 0.5 + np.arange(n) * 2 * np.pi / n)
        rad = radius * rng.uniform(0.8, 1.0, n)
    poly = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    return extrude(poly, height), {"kind": kind, "n": n, "radius": radius, "height": height}


def _spow(x: np.ndarray, e: float) -> np.ndarray:
    return np.sign(x) * np.abs(x) ** e


def superquadric(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Superellipsoids (soap bars, pebbles, pillows); primary parameter: horizontal squareness."""
    e_vert = rng.uniform(0.2, 0.55)  # small: flat top and bottom, so it stands
    e_horz = banded(rng, band, 0.2, 1.2)
    a, b = rng.uniform(0.04, 0.075), rng.uniform(0.03, 0.06)
    c = rng.uniform(0.02, 0.07)
    n_eta, n_om = 24, 48
    eta = np.linspace(-np.pi / 2, np.pi / 2, n_eta + 1)[1:-1]
    om = np.linspace(-np.pi, np.pi, n_om, endpoint=False)
    grid_e, grid_o = np.meshgrid(eta, om, indexing="ij")
    ce, se = _spow(np.cos(grid_e), e_vert), _spow(np.sin(grid_e), e_vert)
    ring = np.stack([a * ce * _spow(np.cos(grid_o), e_horz), b * ce * _spow(np.sin(grid_o), e_horz),
                     c * se], axis=-1).reshape(-1, 3)
    verts = np.vstack([ring, [[0, 0, -c], [0, 0, c]]])
    solid = mf.Manifold.hull_points(verts)  # convex for exponents <= 2
    return solid.translate((0.0, 0.0, c)), {"a": a, "b": b, "c": c, "e_vert": e_vert,
                                            "e_horz": e_horz}


def box(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Rounded or chamfered boxes; primary parameter: the rounding as a share of the thickness."""
    dims = np.array([rng.uniform(0.06, 0.15), rng.uniform(0.05, 0.11), rng.uniform(0.03, 0.16)])
    share = banded(rng, band, 0.05, 0.48)
    cut = share * float(dims.min())
    half = dims / 2 - cut
    if rng.uniform() < 0.5:
        kind = "rounded"
        corners = [mf.Manifold.sphere(cut, 16).translate(tuple(s * half))
                   for s in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)]
        solid = mf.Manifold.batch_hull(corners)
    else:
        kind = "chamfered"
        slabs = [mf.Manifold.cube(tuple(dims - 2 * cut * (1 - np.eye(3)[i])), center=True)
                 for i in range(3)]
        solid = mf.Manifold.batch_hull(slabs)
    return solid.translate((0.0, 0.0, dims[2] / 2)), {"kind": kind, "dims": dims.tolist(),
                                                      "cut": cut}


def composite(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """L, T and U blocks: unions of bars extruded to a depth; primary parameter: bar thickness."""
    kind = ["L", "T", "U"][int(rng.integers(0, 3))]
    w, h = rng.uniform(0.08, 0.15), rng.uniform(0.08, 0.14)
    t = banded(rng, band, 0.2, 0.45) * min(w, h)
    depth = rng.uniform(0.03, 0.07)
    sq = mf.CrossSection.square
    if kind == "L":
        section = sq((w, t)) + sq((t, h))
    elif kind == "T":
        section = sq((w, t)).translate((0.0, h - t)) + sq((t, h)).translate(((w - t) / 2, 0.0))
    else:
        section = sq((w, t)) + sq((t, h)) + sq((t, h)).translate((w - t, 0.0))
    solid = mf.Manifold.extrude(section, depth).translate((-w / 2, -h / 2, 0.0))
    return solid, {"kind": kind, "w": w, "h": h, "t": t, "depth": depth}


def ring(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Rings, tori, washers and nuts (the family held out whole for the test split)."""
    kind = ["torus", "washer", "nut"][int(rng.integers(0, 3))]
    outer = rng.uniform(0.045, 0.075)
    hole = banded(rng, band, 0.3, 0.7)
    if kind == "torus":
        minor = outer * (1 - hole) / 2
        solid = torus(outer - minor, minor).translate((0.0, 0.0, minor))
        return solid, {"kind": kind, "outer": outer, "minor": minor}
    height = rng.uniform(0.02, 0.06)
    n = SEGMENTS if kind == "washer" else 6
    ang = np.arange(n) * 2 * np.pi / n
    disc = extrude(np.column_stack([outer * np.cos(ang), outer * np.sin(ang)]), height)
    bore = mf.Manifold.cylinder(height + 0.02, outer * hole, outer * hole, SEGMENTS)
    solid = disc - bore.translate((0.0, 0.0, -0.01))
    return solid, {"kind": kind, "outer": outer, "hole": hole, "height": height}


def cone(rng: np.random.Generator, band: str) -> tuple[mf.Manifold, dict]:
    """Cones and frusta (lampshade, bucket, funnel-like); primary parameter: top / base radius."""
    r_base, height = rng.uniform(0.04, 0.075), rng.uniform(0.05, 0.17)
    ratio = banded(rng, band, 0.0, 0.9)
    r_top = r_base * ratio
    if rng.uniform() < 0.3:  # inverted: wide top (a bucket); keep a stable foot
        r_base, r_top = max(r_top, 0.5 * r_base), r_base
    profile = [(0.0, 0.0), (r_base, 0.0), (r_top, height), (0.0, height)]
    if r_top < 1e-4:
        profile = [(0.0, 0.0), (r_base, 0.0), (0.0, height)]
    return revolve(np.asarray(profile)), {"r_base": r_base, "r_top": r_top, "height": height}


Generator = Callable[[np.random.Generator, str], tuple[mf.Manifold, dict]]
FAMILIES: dict[str, Generator] = {
    "bottle": bottle, "cup": cup, "mug": mug, "prism": prism, "superquadric": superquadric,
    "box": box, "composite": composite, "cone": cone, "ring": ring,
}


def generate(family: str, seed: int, band: str) -> tuple[mf.Manifold, dict]:
    """The family's object for ``seed`` in ``band``; raises ValueError on an unknown name."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; valid: {sorted(FAMILIES)}")
    if band not in BANDS:
        raise ValueError(f"unknown band {band!r}; valid: {sorted(BANDS)}")
    solid, params = FAMILIES[family](np.random.default_rng(seed), band)
    if solid.status() != mf.Error.NoError or solid.is_empty() or solid.volume() <= 0:
        raise RuntimeError(f"{family} seed {seed}: generator produced an invalid solid")
    return solid, {k: (round(v, 6) if isinstance(v, float) else v) for k, v in params.items()}


__all__ = ["FAMILIES", "BANDS", "generate", "banded"]
