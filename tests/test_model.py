"""The compiled scene matches tactofind_envs.constants (names, counts, ranges, sensing volumes)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tactofind_envs import constants as C
from tactofind_envs import paths
from tactofind_envs.world import scene
from tactofind_envs.world.primitives import default_primitives


@pytest.fixture(scope="module")
def compiled():
    sc = scene.compile_scene(default_primitives()[:3])
    data = mujoco.MjData(sc.model)
    mujoco.mj_forward(sc.model, data)
    return sc, data


def _names(model, objtype, count):
    return [mujoco.mj_id2name(model, objtype, i) for i in range(count)]


def test_bare_scene_xml_compiles():
    model = mujoco.MjModel.from_xml_path(str(paths.scene_xml()))
    assert model.nu == len(C.ROBOT_ACTUATORS)
    assert model.njnt == len(C.ROBOT_JOINTS)


def test_joints_and_ranges(compiled):
    sc, _ = compiled
    model = sc.model
    robot = [n for n in _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
             if not n.startswith(C.OBJECT_PREFIX)]
    assert tuple(robot) == C.ROBOT_JOINTS
    assert len(C.FINGER_JOINTS) == 9 and len(C.MOUNT_JOINTS) == 4
    # One free joint per (movable) object, nothing else.
    assert model.njnt == len(C.ROBOT_JOINTS) + len(sc.objects)
    for name in C.ROBOT_JOINTS:
        joint = model.joint(name)
        assert bool(model.jnt_limited[joint.id]), name
        np.testing.assert_allclose(model.jnt_range[joint.id], C.JOINT_RANGES[name], atol=1e-6,
                                   err_msg=name)
    for name in C.FINGER_JOINTS:
        assert model.jnt_type[model.joint(name).id] == mujoco.mjtJoint.mjJNT_HINGE
    for name in C.MOUNT_JOINTS[:3]:
        assert model.jnt_type[model.joint(name).id] == mujoco.mjtJoint.mjJNT_SLIDE


def test_actuators(compiled):
    model = compiled[0].model
    assert model.nu == 13
    names = _names(model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu)
    assert tuple(names) == C.ROBOT_ACTUATORS
    for name in C.ROBOT_ACTUATORS:
        act = model.actuator(name)
        joint = model.actuator_trnid[act.id, 0]
        assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint) == name
        low, high = model.actuator_ctrlrange[act.id]
        jlow, jhigh = C.JOINT_RANGES[name]
        assert model.actuator_ctrllimited[act.id]
        assert jlow - 1e-6 <= low < high <= jhigh + 1e-6, name


def test_sensors(compiled):
    model = compiled[0].model
    touch = [model.sensor(n) for n in C.TOUCH_SENSORS]
    assert len(touch) == 3
    for s in touch:
        assert model.sensor_type[s.id] == mujoco.mjtSensor.mjSENS_TOUCH
        site = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, model.sensor_objid[s.id])
        assert site in C.TOUCH_SITES
    n_touch = sum(model.sensor_type == mujoco.mjtSensor.mjSENS_TOUCH)
    assert n_touch == 3
    for name, site in zip(C.TIP_POS_SENSORS, C.TIP_SITES, strict=True):
        s = model.sensor(name)
        assert model.sensor_type[s.id] == mujoco.mjtSensor.mjSENS_FRAMEPOS
        assert model.sensor_objid[s.id] == model.site(site).id


def test_named_elements_exist(compiled):
    model = compiled[0].model
    for name in (*C.TIP_SITES, *C.TOUCH_SITES):
        model.site(name)
    for name in (C.TABLE_GEOM, *C.BIN_WALL_GEOMS, *C.TIP_GEOMS):
        model.geom(name)
    for name in C.CAMERAS:
        model.camera(name)
    model.body(C.PALM_BODY)
    model.body(C.MOUNT_Z_BODY)


def test_bin_matches_constants(compiled):
    model = compiled[0].model
    inner = []
    for name in C.BIN_WALL_GEOMS:
        g = model.geom(name).id
        pos, size = model.geom_pos[g], model.geom_size[g]
        axis = 0 if name.endswith("x") else 1
        inner.append(abs(pos[axis]) - size[axis])
        assert pos[2] + size[2] == pytest.approx(C.BIN_WALL_HEIGHT)
    np.testing.assert_allclose(inner, C.BIN_HALF_SIZE, atol=1e-9)


def test_touch_sites_are_capsules_covering_the_tips(compiled):
    model, data = compiled[0].model, compiled[1]
    for site_name, geom_name in zip(C.TOUCH_SITES, C.TIP_GEOMS, strict=True):
        s, g = model.site(site_name).id, model.geom(geom_name).id
        assert model.site_type[s] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert model.site_bodyid[s] == model.geom_bodyid[g]
        assert model.geom_size[g, 0] == pytest.approx(C.TIP_RADIUS)
        # Same axis and centre, in the world frame.
        np.testing.assert_allclose(data.site_xpos[s], data.geom_xpos[g], atol=1e-9)
        site_axis = data.site_xmat[s].reshape(3, 3)[:, 2]
        geom_axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
        assert abs(site_axis @ geom_axis) == pytest.approx(1.0, abs=1e-9)
        # Radius and half-length at least the tip's: every point of the tip is inside the site.
        r_site, h_site = model.site_size[s, :2]
        r_geom, h_geom = model.geom_size[g, :2]
        assert r_site >= r_geom and h_site >= h_geom
        # Sample the tip surface and check containment in the sensing capsule.
        rng = np.random.default_rng(0)
        axis = geom_axis
        centre = data.geom_xpos[g]
        dirs = rng.normal(size=(500, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        ts = rng.uniform(-h_geom, h_geom, size=500)
        points = centre + ts[:, None] * axis + r_geom * dirs
        t = np.clip((points - centre) @ site_axis, -h_site, h_site)
        dist = np.linalg.norm(points - (centre + t[:, None] * site_axis), axis=1)
        assert (dist <= r_site + 1e-9).all()


def test_tip_sites_at_the_tip_ends(compiled):
    model, data = compiled[0].model, compiled[1]
    for site_name, geom_name in zip(C.TIP_SITES, C.TIP_GEOMS, strict=True):
        s, g = model.site(site_name).id, model.geom(geom_name).id
        axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
        offset = data.site_xpos[s] - data.geom_xpos[g]
        # The tip centre lies on the capsule's axis at its lower end.
        assert np.linalg.norm(np.cross(offset, axis)) < 1e-9
        assert abs(offset @ axis) == pytest.approx(model.geom_size[g, 1], abs=1e-9)


def test_hand_collision_bits(compiled):
    model = compiled[0].model
    palm = model.body(C.PALM_BODY).id
    hand_bodies = {palm} | {b for b in range(model.nbody) if _is_below(model, b, palm)}
    for g in range(model.ngeom):
        if model.geom_bodyid[g] in hand_bodies and model.geom_contype[g]:
            assert model.geom_contype[g] == 2 and model.geom_conaffinity[g] == 1
    for o in compiled[0].objects:
        for g in o.geoms:
            assert model.geom_contype[g] == 1 and model.geom_conaffinity[g] == 3


def _is_below(model, body, ancestor):
    while body != 0:
        if body == ancestor:
            return True
        body = model.body_parentid[body]
    return False


def _lowest_point(model, data, geom) -> float:
    """World height of a box's or a flat cylinder's lowest point (m)."""
    rotation = data.geom_xmat[geom].reshape(3, 3)
    size = model.geom_size[geom]
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
        axis_z = abs(rotation[2, 2])
        return float(data.geom_xpos[geom][2] - size[1] * axis_z
                     - size[0] * np.sqrt(max(0.0, 1.0 - axis_z ** 2)))
    assert model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX
    corners = np.array(np.meshgrid(*[(-s, s) for s in size[:3]])).reshape(3, -1).T
    return float((data.geom_xpos[geom] + corners @ rotation.T)[:, 2].min())


def test_the_palm_cannot_touch_the_world_so_its_pairs_are_excluded(compiled):
    """xml/scene.xml excludes palm-world pairs from collision detection: that is exact only
    while the palm's lowest point, at the mount's lowest height, clears every world geom by a
    margin (the mount's range limit is soft: a press may overrun it by well under 1 cm)."""
    model = compiled[0].model
    palm = model.body(C.PALM_BODY).id
    world_pair = [i for i in range(model.nexclude)
                  if {model.exclude_signature[i] >> 16, model.exclude_signature[i] & 0xFFFF}
                  == {0, palm}]
    assert world_pair, "scene.xml no longer excludes the palm-world pairs"
    data = mujoco.MjData(model)
    mount_z = model.joint("dclaw_mount_z")
    data.qpos[mount_z.qposadr[0]] = mount_z.range[0]
    mujoco.mj_kinematics(model, data)
    palm_geoms = [g for g in range(model.ngeom)
                  if model.geom_bodyid[g] == palm and model.geom_contype[g]]
    palm_low = min(_lowest_point(model, data, g) for g in palm_geoms)
    world_tops = [data.geom_xpos[g][2] + (model.geom_size[g][2] if model.geom_type[g]
                                          == mujoco.mjtGeom.mjGEOM_BOX else 0.0)
                  for g in range(model.ngeom)
                  if model.geom_bodyid[g] == 0 and model.geom_contype[g]]
    assert palm_low > max(world_tops) + 0.01  # measured: 0.08 m against the walls' 0.05 m


@pytest.mark.parametrize("fingers", [(0.0, -2.0, -2.0), (0.0, 2.0, 2.0), (1.35, 2.0, 2.0)])
def test_the_lowest_mount_keeps_the_palm_clear_with_the_exclusion_removed(fingers):
    """The mount commanded in one step from its home height to its lowest setpoint, the
    fingers folded every way (the only force pressing the hand down is its own actuator): it
    overruns its range by under 1 cm (measured: 7 mm, far harsher than a ramped move) and no
    palm-world contact appears when the excluded pairs are collided again."""
    model = mujoco.MjModel.from_xml_path(str(paths.scene_xml()))
    model.exclude_signature[:] = 0  # what the exclusion leaves out, collided again
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    palm = model.body(C.PALM_BODY).id
    mount_z = model.actuator("dclaw_mount_z").id
    data.ctrl[mount_z] = model.actuator_ctrlrange[mount_z][0]
    data.ctrl[4:] = np.tile(fingers, 3)
    lowest = np.inf
    for _ in range(2000):
        mujoco.mj_step(model, data)
        lowest = min(lowest, data.qpos[model.joint("dclaw_mount_z").qposadr[0]])
        for contact in data.contact[:data.ncon]:
            bodies = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
            assert not {palm, 0} <= bodies
    assert lowest > model.joint("dclaw_mount_z").range[0] - 0.01
