"""Geometry of the kinematic twin: the hand's fixed poses in the mount frame, vertical ray
footprints under the fingertips, and the closing sweep of a finger about its J1 axis.

Everything here is MuJoCo's own geometry: forward kinematics (``mj_kinematics``) on a scratch
MjData for the hand's poses, ``mj_multiRay`` for the surfaces below the tips and
``mj_geomDistance`` for the first contact of a sweeping fingertip capsule. Nothing integrates.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from tactofind_envs import constants as C

RAY_GROUP = 5  # the twin's copy of the model puts object collision geoms in this group
RAY_HEIGHT = 100.0  # m: rays fan out from this far above the probe, so they are near-vertical
# (a 3 cm footprint offset tilts a ray by 3e-4 rad: 60 um of horizontal error at 0.2 m)
# Footprint of a fingertip's lower hemisphere: ray offsets (fractions of the tip radius).
_RINGS = ((0.0, 1), (0.55, 6), (0.9, 6))
CAPSULE_SPHERES = 4  # spheres along each tip capsule's axis for its footprint (0.7 mm sag)
SWEEP_TOL = 1e-4  # m: a sweeping tip this close to an object surface touches it
SWEEP_STEP = 1e-3  # rad between the tabled poses of a closing finger (<= 0.15 mm of tip motion)
_NOT_SAMPLED = np.full(C.NUM_FINGERS + 1, np.inf)  # descent's answer before any part is read
RAY_SKIP_MARGIN = 0.001  # m added to a geom's bounding sphere before a ray call is skipped
_PART_TYPES = (int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_CYLINDER))


def footprint_offsets(radius: float = C.TIP_RADIUS) -> tuple[np.ndarray, np.ndarray]:
    """(R, 2) horizontal ray offsets under a tip sphere and (R,) the sphere's lower surface
    height above its lowest point's level: a sphere of ``radius`` centered at c touches a
    surface at height h under offset o when c_z = h + lift[o]."""
    offsets, lift = [], []
    for frac, count in _RINGS:
        for k in range(count):
            a = 2 * math.pi * k / count + (0.3 if frac > 0.6 else 0.0)
            offsets.append((frac * radius * math.cos(a), frac * radius * math.sin(a)))
            lift.append(radius * math.sqrt(1.0 - frac * frac))
    return np.array(offsets), np.array(lift)


def rotation_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array([
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ])


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(S, 3, 3) rotations of each of ``angles`` about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    c, s = np.cos(angles)[:, None, None], np.sin(angles)[:, None, None]
    return c * np.eye(3) + s * cross + (1.0 - c) * np.outer(axis, axis)


# HandFrames.world's positions, shifted to the mount (the rest only turn with its yaw)
PLACED = ("tips", "geom_pos", "anchor", "points", "tip_points")


class HandFrames:
    """The hand's geometry in the mount frame (mount at the origin, yaw 0) for a finger pose:
    tip sites, tip geom poses, J1 anchors and axes, and the downward-facing sample points of
    the hand's surface (for vertical rays). Computed once per pose by forward kinematics on a
    scratch MjData, then rotated by the mount yaw and shifted by its position (the yaw hinge
    passes through the mount's x, y)."""

    def __init__(self, model: mujoco.MjModel, hand):
        self.model, self.hand = model, hand
        self.scratch = mujoco.MjData(model)
        self.j1 = np.array([model.joint(f"{f}_j1").id for f in C.FINGERS])
        tips = {int(g) for g in hand.tip_geoms}
        robot = {int(model.jnt_bodyid[model.joint(n).id]) for n in C.ROBOT_JOINTS}
        self.parts = [g for g in range(model.ngeom)
                      if model.geom_contype[g] != 0 and g not in tips
                      and self._on_robot(int(model.geom_bodyid[g]), robot)
                      and int(model.geom_type[g]) in _PART_TYPES]
        self.offsets, self.lift = footprint_offsets()
        self._cache: dict[bytes, dict] = {}
        self._rotated: dict[tuple, dict] = {}

    def _on_robot(self, body: int, robot_bodies: set) -> bool:
        while body > 0:
            if body in robot_bodies:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def local(self, pose) -> dict:
        fingers = np.ascontiguousarray(np.broadcast_to(np.asarray(pose, float), (3, 3)))
        key = fingers.tobytes()
        if key not in self._cache:
            self._cache[key] = self._compute(fingers)
        return self._cache[key]

    def _compute(self, fingers: np.ndarray) -> dict:
        m, d, hand, z0 = self.model, self.scratch, self.hand, 0.4
        d.qpos[:] = 0.0
        d.qpos[hand.mount_qpos] = (0.0, 0.0, z0, 0.0)
        d.qpos[hand.finger_qpos] = fingers
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)  # joint anchors and axes (xanchor, xaxis)
        shift = np.array([0.0, 0.0, z0])
        out = {
            "tips": d.site_xpos[hand.tip_sites] - shift,
            "geom_pos": d.geom_xpos[hand.tip_geoms] - shift,
            "geom_mat": d.geom_xmat[hand.tip_geoms].reshape(3, 3, 3).copy(),
            "anchor": d.xanchor[self.j1] - shift,
            "axis": d.xaxis[self.j1].copy(),
        }
        # Vertical-ray samples, (x, y, z of the hand surface above that ray) and the part:
        # tips 0..2 (each capsule as spheres along its axis, a footprint under each), 3 the rest.
        points, part = [], []
        for f in range(C.NUM_FINGERS):
            low = out["tips"][f]
            high = 2 * out["geom_pos"][f] - low
            for s in np.linspace(0.0, 1.0, CAPSULE_SPHERES):
                c = low + s * (high - low)
                pts = np.column_stack([c[0] + self.offsets[:, 0], c[1] + self.offsets[:, 1],
                                       c[2] - self.lift])
                points.append(pts)
                part += [f] * len(pts)
        for g in self.parts:
            pts = _lower_surface_points(m, d, g) - shift
            points.append(pts)
            part += [C.NUM_FINGERS] * len(pts)
        out["points"] = np.vstack(points)
        out["part"] = np.array(part)
        return out

    def world(self, pose, mount, names: tuple[str, ...] = PLACED) -> dict:
        """The local frames of ``pose`` placed at ``mount`` (x, y, z, yaw); the rotated
        frames are cached per (pose, yaw), so a call is a few additions. ``names``: the
        positions to place (a subset of PLACED; the others are left out of the answer)."""
        yaw = float(mount[3])
        key = (np.asarray(pose, float).tobytes(), yaw)
        rotated = self._rotated.get(key)
        if rotated is None:
            loc = self.local(pose)
            rot = rotation_z(yaw)
            tips_only = loc["part"] < C.NUM_FINGERS
            rotated = {
                "tips": loc["tips"] @ rot.T,
                "geom_pos": loc["geom_pos"] @ rot.T,
                "geom_mat": np.einsum("ij,fjk->fik", rot, loc["geom_mat"]),
                "anchor": loc["anchor"] @ rot.T,
                "axis": loc["axis"] @ rot.T,
                "points": loc["points"] @ rot.T,
                "tip_points": (loc["points"] @ rot.T)[tips_only],
            }
            for prefix, part in (("", loc["part"]), ("tip_", loc["part"][tips_only])):
                rotated[prefix + "part"] = part  # contiguous runs, one per hand part
                starts = np.flatnonzero(np.r_[True, part[1:] != part[:-1]])
                rotated[prefix + "starts"] = starts
                rotated[prefix + "runs"] = part[starts]  # the part of each run
                # the sample points' x, y bounds and each run's lowest z (mount at the origin):
                # a shift of the mount shifts them as it shifts every point
                points = rotated[prefix + "points"]
                rotated[prefix + "xy_low"] = points[:, :2].min(axis=0)
                rotated[prefix + "xy_high"] = points[:, :2].max(axis=0)
                rotated[prefix + "run_low"] = np.minimum.reduceat(points[:, 2], starts)
            if len(self._rotated) > 256:
                self._rotated.clear()
            self._rotated[key] = rotated
            rotated["fixed"] = {k: v for k, v in rotated.items() if k not in PLACED}
        shift = np.asarray(mount[:3], float)
        out = dict(rotated["fixed"])
        out["shift"] = shift
        for name in names:
            out[name] = rotated[name] + shift
        return out


def _lower_surface_points(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> np.ndarray:
    """Sample points of a box's or cylinder's lower half (world frame)."""
    pos, mat, size = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
    if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_BOX):
        grid = np.array(np.meshgrid(*[np.linspace(-1, 1, 3)] * 3, indexing="ij")).reshape(3, -1).T
        local = grid * size
    else:  # cylinder: both end discs, a ring of 12 and the center
        a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
        ring = np.column_stack([size[0] * np.cos(a), size[0] * np.sin(a), np.zeros(12)])
        disc = np.vstack([ring, np.zeros(3)])
        local = np.vstack([disc + [0, 0, size[1]], disc - [0, 0, size[1]]])
    world = local @ mat.T + pos
    z = world[:, 2]
    return world[z <= 0.5 * (z.min() + z.max()) + 1e-9]


class RayCaster:
    """Near-vertical rays from far above, one ``mj_multiRay`` call for every sample point of
    a query, against the objects' collision geoms; the table and the bin walls (fixed
    axis-aligned boxes and the z = 0 plane) are answered from their model sizes."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, wall_geoms,
                 object_geoms=None):
        self.model, self.data = model, data
        # the geoms in RAY_GROUP (the objects'), for skipping the ray call when no bounding
        # sphere comes near a query's footprint; None: always cast
        self.object_geoms = None if object_geoms is None else np.asarray(object_geoms, int)
        if self.object_geoms is not None:
            rbound = model.geom_rbound[self.object_geoms]
            # rbound 0 means unbounded (planes, hfields): never skip
            self._reach = np.where(rbound > 0, rbound + RAY_SKIP_MARGIN, np.inf).tolist()
        self.groups = np.zeros(mujoco.mjNGROUP, np.uint8)
        self.groups[RAY_GROUP] = 1
        # bin walls: (x_lo, x_hi, y_lo, y_hi, z_top) from the compiled model
        walls = []
        for g in wall_geoms:
            pos, size = model.geom_pos[g], model.geom_size[g]
            walls.append((pos[0] - size[0], pos[0] + size[0], pos[1] - size[1],
                          pos[1] + size[1], pos[2] + size[2]))
        self.walls = np.array(walls).reshape(-1, 5)
        # the largest |x| and |y| that no wall covers (the bin's inner faces)
        x_walls = [w for w in walls if w[3] - w[2] > w[1] - w[0]]  # long in y: at +-x
        y_walls = [w for w in walls if w[1] - w[0] > w[3] - w[2]]
        self.inner = np.array([min(min(abs(w[0]), abs(w[1])) for w in x_walls),
                               min(min(abs(w[2]), abs(w[3])) for w in y_walls)])
        self._buffers: dict[int, tuple] = {}

    def floor(self, xy: np.ndarray, lo: np.ndarray | None = None,
              hi: np.ndarray | None = None) -> np.ndarray:
        """(N,) height of the table or a wall top under each (x, y); ``lo``, ``hi``: the
        points' per-axis minimum and maximum, when the caller has them."""
        out = np.zeros(len(xy))
        if lo is None:
            lo, hi = xy.min(axis=0), xy.max(axis=0)
        # all inside the walls (|x| and |y| of every point below the inner faces): the table
        if max(-lo[0], hi[0]) < self.inner[0] and max(-lo[1], hi[1]) < self.inner[1]:
            return out
        outside = (np.abs(xy) >= self.inner).any(axis=1)
        if outside.any():
            w, p = self.walls, xy[outside]
            over = ((p[:, None, 0] >= w[:, 0]) & (p[:, None, 0] <= w[:, 1])
                    & (p[:, None, 1] >= w[:, 2]) & (p[:, None, 1] <= w[:, 3]))
            out[outside] = np.where(over, w[:, 4], 0.0).max(axis=1, initial=0.0)
        return out

    def heights(self, xy: np.ndarray, lo: np.ndarray | None = None,
                hi: np.ndarray | None = None, near: bool | None = None) -> np.ndarray:
        """(N,) height of the first surface under each (x, y): object, wall top or table;
        ``lo``, ``hi``: the points' per-axis minimum and maximum, ``near``: ``_any_near`` of
        them, when the caller has them."""
        if lo is None:
            lo, hi = xy.min(axis=0), xy.max(axis=0)
        if not (self._any_near(lo, hi) if near is None else near):
            # Rays run from the first point's (x, y), RAY_HEIGHT up, to each point on the
            # table's plane: above the table they stay over the points' bounding box. No
            # object geom's bounding sphere reaches over it, so each ray misses, or meets a
            # geom below the table (a height the table's 0 overrides): the floor, as cast.
            return self.floor(xy, lo, hi)
        n = len(xy)
        if n not in self._buffers:
            self._buffers[n] = (np.zeros(3 * n), np.zeros(n, np.int32), np.zeros(n))
            self._buffers[n][0].reshape(n, 3)[:, 2] = -RAY_HEIGHT  # (the ray call reads only)
        vec, geomid, dist = self._buffers[n]
        origin = np.array([xy[0, 0], xy[0, 1], RAY_HEIGHT])
        vec.reshape(n, 3)[:, :2] = xy - origin[:2]
        mujoco.mj_multiRay(self.model, self.data, origin, vec, self.groups, 1, -1,
                           geomid, dist, None, n, 10 * RAY_HEIGHT)
        height = np.where(geomid >= 0, RAY_HEIGHT * (1.0 - dist), -np.inf)
        return np.maximum(height, self.floor(xy, lo, hi))

    def _any_near(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Whether an object geom's bounding sphere (``geom_rbound`` about ``geom_xpos``, plus
        RAY_SKIP_MARGIN) reaches over the box [lo, hi] in x, y."""
        if self.object_geoms is None:
            return True
        x0, y0 = float(lo[0]), float(lo[1])
        x1, y1 = float(hi[0]), float(hi[1])
        for (cx, cy, _), r in zip(self.data.geom_xpos[self.object_geoms].tolist(), self._reach,
                                  strict=True):
            dx = max(x0 - cx, cx - x1, 0.0)
            dy = max(y0 - cy, cy - y1, 0.0)
            if dx * dx + dy * dy <= r * r:
                return True
        return False

    def descent(self, frames: dict, include_parts: bool = True) -> np.ndarray:
        """How far the hand in ``frames`` can move straight down before each part touches a
        surface: (4,) m, the three tips then the rest of the hand (inf when not sampled)."""
        key = "" if include_parts else "tip_"
        out = _NOT_SAMPLED.copy()
        shift = frames.get("shift")
        if shift is None:  # frames from elsewhere: bounds from the points
            lo = hi = near = None
        else:  # the bounds and run minima of HandFrames.world, shifted as the points are
            lo, hi = frames[key + "xy_low"] + shift[:2], frames[key + "xy_high"] + shift[:2]
            near = self._any_near(lo, hi)
            if (not near and max(-lo[0], hi[0]) < self.inner[0]
                    and max(-lo[1], hi[1]) < self.inner[1]):
                # inside the walls, no object near: every height is the table's 0, each
                # run's gap its lowest point's height
                out[frames[key + "runs"]] = frames[key + "run_low"] + shift[2]
                return out
        points = frames[key + "points"]
        gap = points[:, 2] - self.heights(points[:, :2], lo, hi, near)
        out[frames[key + "runs"]] = np.minimum.reduceat(gap, frames[key + "starts"])
        return out


class FingerSweep:
    """Fingers closing about their J1 axes (J0, J2 fixed) until each tip capsule touches an
    object: conservative advancement on ``mj_geomDistance`` over a table of the tip's poses
    at SWEEP_STEP increments of J1 (rigid rotations about the J1 axis, cached per hand yaw;
    a pure mount translation only shifts them). The tip geom's pose is written into
    ``data`` for each query (no kinematics pass); the caller restores the robot state."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, hand, frames: HandFrames,
                 object_geoms, tables: dict | None = None):
        self.model, self.data, self.hand, self.frames = model, data, hand, frames
        self.object_geoms = np.asarray(object_geoms, int)
        self.rbound = model.geom_rbound[self.object_geoms]
        self.half = float(model.geom_size[hand.tip_geoms[0], 1])
        self.radius = float(model.geom_size[hand.tip_geoms[0], 0])
        # the hand is the same in every scene: a world passes its tables on to the next model
        self._tables: dict[tuple, dict] = {} if tables is None else tables

    def table(self, pose, yaw: float, span: float) -> dict:
        """Tip geom positions (3, S, 3), matrices (3, S, 9) and tip sites (3, S, 3) at J1 =
        pose's + k * SWEEP_STEP (k = 0..S-1, the last one exactly ``span``), mount at the
        origin; and each finger's speed bound (m of tip motion per rad)."""
        key = (np.asarray(pose, float).tobytes(), yaw, span)
        found = self._tables.get(key)
        if found is not None:
            return found
        rot = self.frames.world(pose, (0.0, 0.0, 0.0, yaw))
        angles = np.append(np.arange(0.0, span, SWEEP_STEP), span)
        pos, mat, site, reach = [], [], [], []
        for f in range(C.NUM_FINGERS):
            a, u = rot["anchor"][f], rot["axis"][f]
            rots = axis_rotations(u, angles)  # (S, 3, 3)
            pos.append(a + (rots @ (rot["geom_pos"][f] - a)))
            mat.append((rots @ rot["geom_mat"][f]).reshape(len(angles), 9))
            site.append(a + (rots @ (rot["tips"][f] - a)))
            ends = rot["geom_pos"][f] + np.outer((-self.half, self.half), rot["geom_mat"][f][:, 2])
            rel = ends - a
            reach.append(np.linalg.norm(rel - np.outer(rel @ u, u), axis=1).max() + self.radius)
        found = {"angles": angles, "pos": np.array(pos), "mat": np.array(mat),
                 "site": np.array(site), "reach": np.array(reach)}
        if len(self._tables) > 64:
            self._tables.clear()
        self._tables[key] = found
        return found

    def sweep(self, pose, mount, span: float, normals: bool = False):
        """Close every finger of ``pose`` at ``mount`` by up to ``span`` rad; returns (3,)
        swept angles (``span`` without contact), (3,) object geom touched (-1 none),
        (3, 3) tip-site positions at contact (else at the end of the sweep) and, with
        ``normals``, (3, 3) the object's surface normal at each contact (zeros without)."""
        tab = self.table(pose, float(mount[3]), span)
        shift = np.asarray(mount[:3], float)
        last = len(tab["angles"]) - 1
        swept = np.full(C.NUM_FINGERS, span)
        touched = np.full(C.NUM_FINGERS, -1)
        tips = tab["site"][:, last] + shift
        near_all = self._near(tab["site"][:, 0] + shift, tab["site"][:, last] + shift, span,
                              tab["reach"])
        data, model = self.data, self.model
        surface = np.zeros((C.NUM_FINGERS, 3))
        for f in range(C.NUM_FINGERS):
            near = near_all[f]
            if len(near) == 0:
                continue
            tip = int(self.hand.tip_geoms[f])
            pos, mat = tab["pos"][f], tab["mat"][f]
            per_step = tab["reach"][f] * SWEEP_STEP  # largest tip motion per table step
            k = 0
            while True:
                data.geom_xpos[tip] = pos[k] + shift
                data.geom_xmat[tip] = mat[k]
                dist, geom = np.inf, -1
                for g in near:
                    d = mujoco.mj_geomDistance(model, data, tip, g, 0.5, None)
                    if d < dist:
                        dist, geom = d, g
                if dist <= SWEEP_TOL:
                    swept[f], touched[f] = tab["angles"][k], geom
                    tips[f] = tab["site"][f, k] + shift
                    if normals:
                        surface[f] = self._normal(tip, geom, pos[max(k - 3, 0)] + shift,
                                                  mat[max(k - 3, 0)])
                    break
                if k == last:
                    break
                k = min(k + max(1, int(dist / per_step)), last)
        return (swept, touched, tips, surface) if normals else (swept, touched, tips)

    def _normal(self, tip: int, geom: int, pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
        """The object's outward surface normal where the tip (at ``pos``, ``mat``, a few
        table steps before contact) is nearest to it: ``mj_geomDistance``'s segment."""
        self.data.geom_xpos[tip] = pos
        self.data.geom_xmat[tip] = mat
        fromto = np.zeros(6)
        dist = mujoco.mj_geomDistance(self.model, self.data, tip, geom, 0.5, fromto)
        v = fromto[:3] - fromto[3:]  # object point -> tip point: outward when apart
        length = float(np.linalg.norm(v))
        return v / length * (1.0 if dist >= 0 else -1.0) if length > 1e-12 else np.zeros(3)

    def _near(self, start: np.ndarray, end: np.ndarray, span: float, reach: np.ndarray):
        """Per finger, the object geoms whose bounding sphere comes within reach of its
        tip's path (the chord from ``start`` to ``end`` plus the arc's sagitta)."""
        centers = self.data.geom_xpos[self.object_geoms]  # (G, 3)
        seg = end - start  # (3, 3)
        rel = centers[None] - start[:, None]  # (3, G, 3)
        length2 = np.maximum((seg * seg).sum(1), 1e-12)[:, None]
        t = np.clip(np.einsum("fgk,fk->fg", rel, seg) / length2, 0.0, 1.0)
        gap = np.linalg.norm(rel - t[..., None] * seg[:, None], axis=2)
        sagitta = reach * (1 - math.cos(span / 2))
        margin = self.rbound[None] + self.radius + 2 * self.half + sagitta[:, None] + 0.005
        return [[int(g) for g in self.object_geoms[row]] for row in gap <= margin]
