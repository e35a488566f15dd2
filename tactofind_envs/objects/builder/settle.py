"""Physical checks of objects: drop one on a table in a stable pose and see whether it rests.

trimesh's stable poses are quasi-static estimates on the convex hull; a pose that is a saddle or
a cylinder's side can still roll away under MuJoCo's contact model. The build keeps only poses
that pass :func:`settle` (the object lands, stops and stays where it was dropped), and the tests
run the same check on the committed set. :func:`table_scene` is also the five-object scene the
benchmark times. Simulation options follow the suite's scene: dt 2.5 ms, implicitfast, elliptic
cones, impratio 10.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

TABLE_HALF = 0.20  # the bin's inner size is 0.40 x 0.40 m
TIMESTEP = 0.0025


def table_scene(object_specs: list[mujoco.MjSpec], table_half: float = TABLE_HALF,
                plane: bool = False) -> mujoco.MjSpec:
    """A table top at z = 0 plus each object attached as a free body ``o{i}_``.

    The table is a box (so an object that rolls past its edge falls off), or with ``plane`` an
    infinite plane like the bin's floor.
    """
    spec = mujoco.MjSpec()
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    if plane:
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[table_half, table_half, 0.01],
                                friction=[0.5, 0.005, 0.0001], rgba=[0.6, 0.5, 0.4, 1])
    else:
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[table_half, table_half, 0.02], pos=[0, 0, -0.02],
                                friction=[0.5, 0.005, 0.0001], rgba=[0.6, 0.5, 0.4, 1])
    spec.worldbody.add_light(pos=[0, 0, 1.5], dir=[0, 0, -1])
    for i, child in enumerate(object_specs):
        frame = spec.worldbody.add_frame()
        body = frame.attach_body(child.body("object"), f"o{i}_", "")
        body.add_freejoint(name=f"o{i}_free")
    return spec


@dataclasses.dataclass
class SettleResult:
    """How far a dropped object moved (m, rad) and how fast it still moves at the end (m/s)."""

    displacement: float
    rotation: float
    speed: float
    final_z: float
    on_table: bool

    def rests(self, max_disp: float = 0.01, max_rot: float = 0.25, max_speed: float = 0.01) -> bool:
        return (self.on_table and self.displacement < max_disp and self.rotation < max_rot
                and self.speed < max_speed)


def _quat_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    d = abs(float(np.dot(q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2))))
    return 2.0 * float(np.arccos(min(1.0, d)))


def settle(object_spec: mujoco.MjSpec, quat, z: float, duration: float = 1.5,
           drop: float = 0.003) -> SettleResult:
    """Drop the object from ``drop`` m above its resting height ``z`` in pose ``quat``."""
    model = table_scene([object_spec]).compile()
    data = mujoco.MjData(model)
    start_pos = np.array([0.0, 0.0, z + drop])
    start_quat = np.asarray(quat, dtype=np.float64)
    data.qpos[:3], data.qpos[3:7] = start_pos, start_quat
    mujoco.mj_step(model, data, nstep=int(round(duration / model.opt.timestep)))
    pos, q = data.qpos[:3].copy(), data.qpos[3:7].copy()
    return SettleResult(
        displacement=float(np.linalg.norm(pos[:2] - start_pos[:2])),
        rotation=_quat_angle(q, start_quat),
        speed=float(np.linalg.norm(data.qvel[:3])),
        final_z=float(pos[2]),
        on_table=bool(abs(pos[0]) < TABLE_HALF and abs(pos[1]) < TABLE_HALF and pos[2] > -0.01),
    )


def place_in_grid(model: mujoco.MjModel, data: mujoco.MjData, poses: list[tuple],
                  spacing: float, columns: int = 3) -> None:
    """Set the free joints of objects o0..oN on a grid centred on the table, each in (quat, z)."""
    n = len(poses)
    rows = (n + columns - 1) // columns
    for i, (quat, z) in enumerate(poses):
        adr = model.jnt_qposadr[model.joint(f"o{i}_free").id]
        r, c = divmod(i, columns)
        x, y = (c - (min(n, columns) - 1) / 2) * spacing, (r - (rows - 1) / 2) * spacing
        data.qpos[adr:adr + 3] = [x, y, z + 0.002]
        data.qpos[adr + 3:adr + 7] = quat
