"""Fingertip touch: presses on a fixed box register on the tip's end and side, free air reads
exactly zero, the binary threshold is CONTACT_THRESHOLD_N, and observed tip positions are the
sites' forward kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import PRESS_BOX, Rig

import tactofind_envs  # noqa: F401
from tactofind_envs import constants as C
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world.primitives import PrimitiveAsset

FINGERS = range(C.NUM_FINGERS)


def _normals(rig, finger, geoms):
    return [rig.data.contact.frame[i][:3].copy() for i in rig.tip_contacts(finger, geoms)]


def test_press_on_tip_end_registers(box_rig):
    rig = box_rig
    box = rig.scene.objects[0].geoms
    assert (rig.forces() == 0.0).all()
    result = rig.controller.descend()
    assert result.stopped_on_contact and result.contact.all()
    # The tips touch the box top (z = 0.08) with their ends: vertical contact normals.
    for f in FINGERS:
        normals = _normals(rig, f, box)
        assert normals, f"finger {f} has no contact with the box"
        assert all(abs(n[2]) > 0.95 for n in normals)
    np.testing.assert_allclose(result.tips[:, 2] - C.TIP_RADIUS, 0.08, atol=1.5e-3)
    # Press on: a light held contact still reads above the threshold.
    rig.controller.mount_setpoint[2] -= 0.001
    rig.controller.hold(0.3)
    forces = rig.forces()
    print(f"end press: held forces {np.round(forces, 3)} N, area {rig.hand.contact_area(rig.data)}")
    assert (forces > C.CONTACT_THRESHOLD_N).all()
    assert (rig.hand.contact_area(rig.data) > 0).all()


SIDE_BOX = PrimitiveAsset("side_box", "box", (0.03, 0.03, 0.02))
STRAIGHT = (0.0, 0.0, 0.0)  # fingers straight down: tip axes vertical


def test_press_on_tip_side_registers():
    # Straight fingers, tips 1.5 cm above the table; a guarded sideways move of the mount pushes
    # finger 1's tip into the side of a fixed box: the contact lies on the tip's cylindrical side.
    rig = Rig([SIDE_BOX], static=True, positions=[(0.15, 0.052)], fingers=STRAIGHT)
    drop = rig.hand.tip_positions(rig.data)[0, 2] - 0.015
    rig = Rig([SIDE_BOX], static=True, positions=[(0.15, 0.052)], fingers=STRAIGHT,
              mount=(0.0, 0.0, C.HOME_MOUNT[2] - drop, 0.0))
    box = rig.scene.objects[0].geoms
    assert (rig.forces() == 0.0).all()
    z = rig.hand.mount_position(rig.data)[2]
    result = rig.controller.move_mount((0.1, 0.0, z), speed=0.05, guard=True)
    assert result.stopped_on_contact
    np.testing.assert_array_equal(result.contact, [False, True, False])
    g = rig.hand.tip_geoms[1]
    contacts = rig.tip_contacts(1, box)
    assert contacts
    axis = rig.data.geom_xmat[g].reshape(3, 3)[:, 2]
    for i in contacts:
        assert abs(rig.data.contact.frame[i][0]) > 0.99  # normal along x: the box's side face
        along = (rig.data.contact.pos[i] - rig.data.geom_xpos[g]) @ axis
        assert abs(along) <= rig.model.geom_size[g, 1] + 1e-6  # on the cylinder, not the end
    rig.controller.mount_setpoint[0] += 0.001
    rig.controller.hold(0.3)
    forces = rig.forces()
    print(f"side press: held forces {np.round(forces, 3)} N")
    assert forces[1] > C.CONTACT_THRESHOLD_N and forces[0] == 0.0 and forces[2] == 0.0
    assert rig.hand.contact_area(rig.data)[1] > 0


def test_closing_fingers_on_box_sides_registers():
    # Fingers open around the box with the tips at mid-height, then closed onto its faces.
    rig = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], fingers=C.OPEN_FINGER_POSE,
              mount=(0.0, 0.0, 0.25, 0.0))
    box = rig.scene.objects[0].geoms
    assert (rig.forces() == 0.0).all()
    result = rig.controller.close_fingers((0.0, 0.9, 0.9))
    assert result.contact.all()
    for f in FINGERS:
        normals = _normals(rig, f, box)
        assert normals, f"finger {f} has no contact with the box"
        assert all(abs(n[2]) < 0.2 for n in normals), normals  # horizontal: a side face
    rig.controller.hold(0.3)
    forces = rig.forces()
    print(f"closing on box: held forces {np.round(forces, 3)} N")
    assert (forces > C.CONTACT_THRESHOLD_N).all()
    assert (rig.hand.contact_area(rig.data) > 0).all()


def test_free_air_reads_exactly_zero():
    rig = Rig([PRESS_BOX], static=True, positions=[(0.2, 0.2)])
    ctl = rig.controller
    ctl.move_mount((-0.1, -0.1, 0.4))
    ctl.move_fingers(C.OPEN_FINGER_POSE)
    ctl.move_fingers((0.3, 0.8, 0.8))
    ctl.hold(0.2)
    assert (rig.forces() == 0.0).all()
    assert (rig.hand.contact_area(rig.data) == 0.0).all()
    assert not rig.contacts(rig.data).any()


def test_threshold_classifies_as_documented():
    env = LocalizeEnv(object_set="primitives", num_objects=1)
    env.reset(seed=0)
    adr = env.world.hand.touch_adr
    assert (env.data.sensordata[adr] == 0.0).all()
    assert not env.world.read_contacts(env.data).any()
    env.data.sensordata[adr] = [C.CONTACT_THRESHOLD_N * 0.99, C.CONTACT_THRESHOLD_N,
                                C.CONTACT_THRESHOLD_N * 1.01]
    np.testing.assert_array_equal(env.world.read_contacts(env.data), [False, False, True])
    env.data.sensordata[adr] = [5e-4, 0.05, 0.7]  # noise floor, light hold, first touch
    np.testing.assert_array_equal(env.world.read_contacts(env.data), [False, True, True])
    # The threshold the docs state is the one that runs.
    import tactofind_envs.world.sensing as sensing

    documented = f"{C.CONTACT_THRESHOLD_N:g} N"
    assert f"CONTACT_THRESHOLD_N ({documented})" in sensing.__doc__
    env.close()


def test_sensor_noise_is_gaussian_with_a_raised_threshold():
    """Noisy contact: force + N(0, sigma) must exceed 0.02 N + 4 sigma (base_env docs)."""
    sigma = 0.05
    env = LocalizeEnv(object_set="primitives", num_objects=1, sensor_noise=sigma)
    env.reset(seed=0)
    adr = env.world.hand.touch_adr
    threshold = C.CONTACT_THRESHOLD_N + 4 * sigma

    def rate(force):
        env.data.sensordata[adr] = force
        return np.mean([env.world.read_contacts(env.data) for _ in range(4000)])

    assert rate(0.0) < 1e-3  # false alarms: P(Z > 4.4) ~ 5e-6
    assert rate(threshold) == pytest.approx(0.5, abs=0.04)  # at the raised threshold: a coin flip
    assert rate(threshold + sigma) == pytest.approx(0.841, abs=0.03)  # Phi(1)
    assert rate(threshold + 3 * sigma) > 0.99
    env.close()


def test_joint_control_reads_through_the_sensing_model():
    """Joint control runs its substeps in mj_step calls from camera frame to camera frame: the
    state is that of stepping one substep at a time, and the contacts it returns are those
    of the readings delivered in the period (taken per frame, one latency late), never the
    forces themselves: the first reported contact comes at least the latency after the
    first touch."""
    import copy

    from tactofind_envs.world.controllers import HandReadout

    env = LocalizeEnv(object_set="primitives", num_objects=1, control="joint")
    env.reset(seed=0)
    world = env.world
    target = world.initial_object_positions[0]
    world.controller.move_mount((target[0], target[1], 0.45))
    model, data = env.model, env.data
    down = np.zeros(13, np.float32)
    down[2] = -1.0
    first_touch = first_report = None
    for step in range(40):
        twin, sensing = copy.copy(data), copy.deepcopy(world.sensing)
        twin.ctrl[:] = data.ctrl
        latched = world.joint_step(down)
        # replay the same step substep by substep on the twin, with a copy of the sensor
        twin.ctrl[world.hand.mount_act] = world.controller.mount_setpoint
        sensing.start_latch()
        readout = HandReadout(world.hand, twin)
        for sub in range(env.frame_skip):
            mujoco.mj_step(model, twin)
            sensing.advance(1, readout)
            if first_touch is None and (readout.forces() > C.CONTACT_THRESHOLD_N).any():
                first_touch = step * env.frame_skip + sub + 1
        np.testing.assert_array_equal(twin.qpos, data.qpos)
        np.testing.assert_array_equal(latched, sensing.latched)
        if first_report is None and latched.any():
            first_report = (step + 1) * env.frame_skip
    assert first_touch is not None and first_report is not None  # the descent reached it
    latency_steps = round(world.settings.contact_latency / model.opt.timestep)
    assert first_report - first_touch >= latency_steps
    env.close()
