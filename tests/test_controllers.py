"""Guarded-move controllers: mount tracking, guarded descent on a resting object, per-finger
closing, and random joint control without MuJoCo warnings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import PRESS_BOX, Rig

from tactofind_envs import constants as C
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world.primitives import PrimitiveAsset, default_primitives

TARGETS = [
    (0.10, 0.10, 0.40, 0.0),
    (-0.20, 0.15, 0.30, 0.5),
    (0.00, -0.20, 0.55, -1.0),
    (0.25, -0.25, 0.35, 0.0),
    (-0.30, -0.30, 0.30, 2.0),
    (0.05, -0.05, 0.25, 0.0),  # tips 4 cm above the bin floor
    (0.00, 0.00, 0.45, 0.0),
]


def test_mount_reaches_targets_within_2mm():
    rig = Rig([PRESS_BOX], static=True, positions=[(0.2, 0.2)])
    palm = rig.model.body(C.PALM_BODY).id
    errors, held = [], []
    for target in TARGETS:
        rig.controller.move_mount(target[:3], yaw=target[3])
        mount = rig.hand.mount_position(rig.data)
        err = np.linalg.norm(mount[:3] - target[:3])
        errors.append(err)
        assert err < 0.002, (target, mount)
        assert abs(mount[3] - target[3]) < 0.02
        # Mount coordinates are the palm's world position (xml/dclaw.xml convention).
        np.testing.assert_allclose(rig.data.xpos[palm][:2], target[:2], atol=0.002)
        rig.controller.hold(0.2)  # and it stays there
        held.append(np.linalg.norm(rig.hand.mount_position(rig.data)[:3] - target[:3]))
        assert held[-1] < 0.002
    print(f"mount tracking error on arrival: max {max(errors) * 1e3:.3f} mm, median "
          f"{np.median(errors) * 1e3:.3f} mm; after 0.2 s hold: max {max(held) * 1e3:.3f} mm "
          f"({len(TARGETS)} targets)")


def _hand_object_contact(rig, geoms) -> bool:
    for i in range(rig.data.ncon):
        g = rig.data.contact.geom[i]
        if (g[0] in geoms) != (g[1] in geoms) and rig.data.contact.dist[i] <= 0:
            other = g[1] if g[0] in geoms else g[0]
            if rig.model.geom_contype[other] == 2:  # a hand geom
                return True
    return False


CASES = [
    ("box_m", (0.0, 0.0)),
    ("cylinder_m", (0.0, 0.0)),
    ("cylinder_wide", (0.03, 0.0)),
    ("box_flat", (0.0, 0.04)),
    ("box_tall", (-0.02, 0.01)),
]


@pytest.mark.parametrize("name,offset", CASES)
def test_guarded_descent_stops_on_first_contact(name, offset):
    asset = {a.name: a for a in default_primitives()}[name]
    rig = Rig([asset], static=False, positions=[(0.0, 0.0)])
    rig.controller.hold(0.3)  # settle
    obj = rig.scene.objects[0]
    start = rig.data.xipos[obj.body].copy()
    rig.controller.move_mount((offset[0], offset[1], 0.45))
    first = {}

    def watch():
        z = rig.hand.mount_position(rig.data)[2]
        if "z" not in first and _hand_object_contact(rig, obj.geoms):
            first["z"] = first["min"] = z
        if "z" in first:
            first["min"] = min(first["min"], z)

    rig.controller.on_substep = watch
    result = rig.controller.descend()
    rig.controller.hold(0.3)
    rig.controller.on_substep = None
    assert result.stopped_on_contact and result.contact.any(), result
    assert not result.force_stop
    assert "z" in first
    overtravel = first["z"] - first["min"]  # deepest point after the first physical contact
    rig.controller.move_mount((offset[0], offset[1], 0.45))
    rig.controller.hold(0.3)
    moved = np.linalg.norm(rig.data.xipos[obj.body] - start)
    print(f"descent on {name} at {offset}: overtravel past first contact {overtravel * 1e3:.3f} mm,"
          f" object moved {moved * 1e3:.3f} mm")
    assert overtravel <= 0.0012
    assert moved < 0.005


def test_descent_without_object_stops_above_table():
    rig = Rig([PRESS_BOX], static=True, positions=[(0.2, 0.2)])
    rig.controller.move_mount((-0.1, -0.1, 0.45))
    result = rig.controller.descend()
    assert not result.stopped_on_contact
    lowest = rig.hand.tip_positions(rig.data)[:, 2].min() - C.TIP_RADIUS
    assert 0.0 < lowest < 0.006


POST = PrimitiveAsset("post", "box", (0.01, 0.01, 0.04))
CLOSED = (0.0, 0.9, 0.9)


def _record_closing(rig, closed):
    log = []
    rig.controller.on_substep = lambda: log.append(
        (rig.contacts(rig.data), rig.controller.finger_setpoint.copy())
    )
    result = rig.controller.close_fingers(closed)
    rig.controller.on_substep = None
    return result, log


def test_close_fingers_each_finger_stops_on_its_own_contact():
    # A post in finger 2's path only: finger 2 stops on it, fingers 0 and 1 close fully.
    rig = Rig([POST], static=True, positions=[(-0.075, 0.0)], fingers=C.OPEN_FINGER_POSE,
              mount=(0.0, 0.0, 0.25, 0.0))
    result, _ = _record_closing(rig, CLOSED)
    np.testing.assert_array_equal(result.contact, [False, False, True])
    setpoints = rig.controller.finger_setpoint.reshape(3, 3)
    np.testing.assert_allclose(setpoints[:2], np.broadcast_to(CLOSED, (2, 3)))
    stopped = rig.hand.finger_joints(rig.data)[2].copy()
    assert np.abs(stopped - CLOSED).max() > 0.3  # well short of the closed pose
    rig.controller.hold(0.3)
    assert np.abs(rig.hand.finger_joints(rig.data)[2] - stopped).max() < 0.02  # held there
    assert rig.forces()[2] > C.CONTACT_THRESHOLD_N


def test_close_fingers_on_offset_object_freezes_each_finger_at_its_touch():
    rig = Rig([PRESS_BOX], static=True, positions=[(-0.02, 0.0)], fingers=C.OPEN_FINGER_POSE,
              mount=(0.0, 0.0, 0.25, 0.0))
    result, log = _record_closing(rig, CLOSED)
    assert result.contact.all()
    contacts = np.array([c for c, _ in log])
    setpoints = np.array([s.reshape(3, 3) for _, s in log])
    first = [int(np.argmax(contacts[:, f])) for f in range(3)]
    assert len(set(first)) > 1, first  # they touch at different times
    for f in range(3):
        after = setpoints[first[f] + 1 :, f]  # empty for the last finger: the sweep ends there
        assert (after == setpoints[first[f], f] if len(after) == 0 else after == after[0]).all(), (
            f"finger {f} kept moving after its contact")
    # The earliest finger stopped while a later one was still closing.
    early, late = int(np.argmin(first)), int(np.argmax(first))
    span = setpoints[first[early] + 1 : first[late], late]
    assert not (span == span[0]).all()


def _warnings(data) -> dict:
    return {mujoco.mjtWarning(i).name: int(data.warning[i].number)
            for i in range(len(data.warning)) if data.warning[i].number}


@pytest.mark.parametrize("bias", ["uniform", "downward"])
def test_random_joint_control_raises_no_warning(bias):
    env = LocalizeEnv(object_set="primitives", control="joint", num_objects=3)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    steps = round(5.0 / env.dt)
    touched = 0
    for _ in range(steps):
        action = rng.uniform(-1, 1, 13).astype(np.float32)
        if bias == "downward":
            action[2] = rng.uniform(-1.0, 0.2)  # sink into the bin: contacts with objects/table
        obs, _, terminated, truncated, info = env.step(action)
        assert not truncated, info
        touched += int(obs["contact"].any())
        assert np.isfinite(env.data.qpos).all()
    assert _warnings(env.data) == {}
    if bias == "downward":
        assert touched > 0, "the rollout never touched anything"
    print(f"5 s of {bias} random joint control: {steps} steps, {touched} with contact, no warnings")
    env.close()


def _moves(rig):
    """A descent onto a box, a closing of the fingers on it, an opening and a lift: every
    kind of move that can step physics lazily."""
    rig.controller.hold(0.3)
    rig.controller.move_mount((0.0, 0.0, 0.40))
    results = [rig.controller.descend(), rig.controller.close_fingers(CLOSED)]
    rig.controller.move_fingers(C.PROBE_FINGER_POSE)
    results.append(rig.controller.move_mount((0.05, 0.0, 0.45)))
    return results


@pytest.mark.parametrize("scenario", ["assumed-real", "hard"])
def test_lazy_substeps_change_nothing(scenario):
    # Unwatched moves advance the sensing model only at frames and deliveries; a watched run
    # (an observer on every substep) steps one substep at a time. Same state, same readings.
    box = {a.name: a for a in default_primitives()}["box_m"]
    runs = []
    for watched in (False, True):
        rig = Rig([box], static=False, positions=[(0.0, 0.0)], scenario=scenario, seed=3)
        counted = []
        if watched:
            rig.controller.on_substep = lambda counted=counted: counted.append(1)
        results = _moves(rig)
        runs.append((rig, results, len(counted)))
    (lazy, lazy_results, _), (watched, watched_results, substeps) = runs
    assert substeps == watched.controller.substeps == lazy.controller.substeps > 0
    np.testing.assert_array_equal(lazy.data.qpos, watched.data.qpos)
    np.testing.assert_array_equal(lazy.data.qvel, watched.data.qvel)
    assert lazy.sensing.clock == watched.sensing.clock
    assert lazy.sensing.latest.frame_substep == watched.sensing.latest.frame_substep
    for a, b in zip(lazy_results, watched_results, strict=True):
        np.testing.assert_array_equal(a.contact, b.contact)
        np.testing.assert_array_equal(a.tips, b.tips)
        assert a.stopped_on_contact == b.stopped_on_contact
    assert lazy_results[0].stopped_on_contact  # the descent met the box
