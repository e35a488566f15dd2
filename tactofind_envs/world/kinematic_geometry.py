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
_RINGS = ((0.0, 1), (0.5, 6), (0.85, 8))
CAPSULE_SPHERES = 5  # spheres along each tip capsule's axis for its footprint (0.4 mm sag)
SWEEP_TOL = 1e-4  # m: a sweeping tip this close to an object surface touches it
SWEEP_MIN_STEP = 1e-3  # rad: smallest conservative-advancement step (at most ~0.15 mm overlap)
SWEEP_MAX_ITER = 60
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
        self._cache: dict[tuple, dict] = {}

    def _on_robot(self, body: int, robot_bodies: set) -> bool:
        while body > 0:
            if body in robot_bodies:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def local(self, pose) -> dict:
        fingers = np.broadcast_to(np.asarray(pose, float), (3, 3))
        key = tuple(np.round(fingers.reshape(-1), 9))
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

    def world(self, pose, mount) -> dict:
        """The local frames of ``pose`` placed at ``mount`` (x, y, z, yaw)."""
        loc = self.local(pose)
        rot = rotation_z(float(mount[3]))
        shift = np.asarray(mount[:3], float)
        return {
            "tips": loc["tips"] @ rot.T + shift,
            "geom_pos": loc["geom_pos"] @ rot.T + shift,
            "geom_mat": np.einsum("ij,fjk->fik", rot, loc["geom_mat"]),
            "anchor": loc["anchor"] @ rot.T + shift,
            "axis": loc["axis"] @ rot.T,
            "points": loc["points"] @ rot.T + shift,
            "part": loc["part"],
        }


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

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, wall_geoms):
        self.model, self.data = model, data
        self.groups = np.zeros(mujoco.mjNGROUP, np.uint8)
        self.groups[RAY_GROUP] = 1
        # bin walls: (x_lo, x_hi, y_lo, y_hi, z_top) from the compiled model
        walls = []
        for g in wall_geoms:
            pos, size = model.geom_pos[g], model.geom_size[g]
            walls.append((pos[0] - size[0], pos[0] + size[0], pos[1] - size[1],
                          pos[1] + size[1], pos[2] + size[2]))
        self.walls = np.array(walls).reshape(-1, 5)
        self._buffers: dict[int, tuple] = {}

    def floor(self, xy: np.ndarray) -> np.ndarray:
        """(N,) height of the table or a wall top under each (x, y)."""
        w = self.walls
        inside = ((xy[:, None, 0] >= w[:, 0]) & (xy[:, None, 0] <= w[:, 1])
                  & (xy[:, None, 1] >= w[:, 2]) & (xy[:, None, 1] <= w[:, 3]))
        return np.where(inside, w[:, 4], 0.0).max(axis=1, initial=0.0)

    def heights(self, xy: np.ndarray) -> np.ndarray:
        """(N,) height of the first surface under each (x, y): object, wall top or table."""
        n = len(xy)
        if n not in self._buffers:
            self._buffers[n] = (np.zeros(3 * n), np.zeros(n, np.int32), np.zeros(n))
        vec, geomid, dist = self._buffers[n]
        origin = np.array([xy[:, 0].mean(), xy[:, 1].mean(), RAY_HEIGHT])
        v = vec.reshape(n, 3)
        v[:, 0] = xy[:, 0] - origin[0]
        v[:, 1] = xy[:, 1] - origin[1]
        v[:, 2] = -RAY_HEIGHT
        mujoco.mj_multiRay(self.model, self.data, origin, vec, self.groups, 1, -1,
                           geomid, dist, None, n, 10 * RAY_HEIGHT)
        height = np.where(geomid >= 0, RAY_HEIGHT * (1.0 - dist), -np.inf)
        return np.maximum(height, self.floor(xy))

    def descent(self, frames: dict, include_parts: bool = True) -> np.ndarray:
        """How far the hand in ``frames`` can move straight down before each part touches a
        surface: (4,) m, the three tips then the rest of the hand (inf when not sampled)."""
        points, part = frames["points"], frames["part"]
        if not include_parts:
            keep = part < C.NUM_FINGERS
            points, part = points[keep], part[keep]
        gap = points[:, 2] - self.heights(points[:, :2])
        out = np.full(C.NUM_FINGERS + 1, np.inf)
        np.minimum.at(out, part, gap)
        return out


class FingerSweep:
    """A finger closing about its J1 axis (J0, J2 fixed) until its tip capsule touches an
    object: conservative advancement on ``mj_geomDistance``. The tip geom's pose is written
    into ``data`` for each query (no kinematics pass); the caller restores the robot state."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, hand, object_geoms,
                 geom_object):
        self.model, self.data, self.hand = model, data, hand
        self.object_geoms = np.asarray(object_geoms, int)
        self.geom_object = geom_object  # geom id -> object index
        self.rbound = model.geom_rbound[self.object_geoms]
        self.half = float(model.geom_size[hand.tip_geoms[0], 1])
        self.radius = float(model.geom_size[hand.tip_geoms[0], 0])

    def sweep(self, finger: int, frames: dict, theta_span: float) -> tuple[float, int]:
        """Rotate finger ``finger`` from its pose in ``frames`` by up to ``theta_span`` rad;
        returns (angle swept at first contact or the full span, object geom touched or -1)."""
        a = frames["anchor"][finger]
        u = frames["axis"][finger]
        p0 = frames["geom_pos"][finger]
        m0 = frames["geom_mat"][finger]
        site0 = frames["tips"][finger]
        # capsule end points; the farthest capsule point from the axis bounds a tip's speed
        ends = p0 + np.outer((-self.half, self.half), m0[:, 2])
        rel = ends - a
        reach = np.linalg.norm(rel - np.outer(rel @ u, u), axis=1).max() + self.radius
        end_site = a + axis_rotation(u, theta_span) @ (site0 - a)
        near = self._near(site0, end_site, reach * (1 - math.cos(theta_span / 2)))
        if len(near) == 0:
            return theta_span, -1
        data, tip = self.data, int(self.hand.tip_geoms[finger])
        theta, steps = 0.0, 0
        while True:
            rot = axis_rotation(u, theta)
            data.geom_xpos[tip] = a + rot @ (p0 - a)
            data.geom_xmat[tip] = (rot @ m0).reshape(-1)
            dist, geom = np.inf, -1
            for g in near:
                d = mujoco.mj_geomDistance(self.model, data, tip, int(g), 0.5, None)
                if d < dist:
                    dist, geom = d, int(g)
            if dist <= SWEEP_TOL:
                return theta, geom
            steps += 1
            if theta >= theta_span or steps >= SWEEP_MAX_ITER:
                return theta_span, -1
            theta = min(theta + max(dist / reach, SWEEP_MIN_STEP), theta_span)

    def _near(self, start: np.ndarray, end: np.ndarray, sagitta: float) -> np.ndarray:
        """Object geoms whose bounding sphere comes within reach of the tip's path."""
        centers = self.data.geom_xpos[self.object_geoms]
        seg = end - start
        t = np.clip((centers - start) @ seg / max(seg @ seg, 1e-12), 0.0, 1.0)
        gap = np.linalg.norm(centers - (start + t[:, None] * seg), axis=1)
        margin = self.rbound + self.radius + 2 * self.half + sagitta + 0.005
        return self.object_geoms[gap <= margin]
