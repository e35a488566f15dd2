"""The kinematic twin (fidelity="kinematic"): same spaces and scenes as physics, probes and taps
that stop where the geometry says, agreement with physics on fixed seeds, clear refusals."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs import constants as C
from tactofind_envs.world.kinematic import KinematicWorld
from tactofind_envs.world.kinematic_geometry import axis_rotation
from tactofind_envs.world.primitives import PrimitiveAsset
from tactofind_envs.world.tapping import CLOSED_J1, level_mount_z
from tactofind_policies import scripted_policy

OPEN = np.array(C.OPEN_FINGER_POSE, float)

TWIN_TASKS = ("TactoFind/Localize-v1", "TactoFind/Identify-v1", "TactoFind/Retrieve-v1")
BOX = PrimitiveAsset("twin_box", "box", (0.04, 0.03, 0.035))
CYLINDER = PrimitiveAsset("twin_cylinder", "cylinder", (0.045, 0.05))
BALL = PrimitiveAsset("twin_ball", "sphere", (0.05,))


def _make(task, fidelity, **kwargs):
    kwargs.setdefault("object_set", "primitives")
    return gym.make(task, fidelity=fidelity, **kwargs)


def _single(asset) -> gym.Env:
    """A kinematic Localize env whose bin holds ``asset`` alone, reset."""
    env = _make("TactoFind/Localize-v1", "kinematic", object_set=[asset], num_objects=1)
    env.reset(seed=5)
    return env


@pytest.mark.parametrize("task", TWIN_TASKS)
def test_same_spaces_and_scenes(task):
    physics, twin = _make(task, "physics"), _make(task, "kinematic")
    assert physics.observation_space == twin.observation_space
    assert physics.action_space == twin.action_space
    assert isinstance(twin.unwrapped.world, KinematicWorld)
    for seed in (0, 7):
        obs_p, _ = physics.reset(seed=seed)
        obs_k, _ = twin.reset(seed=seed)
        wp, wk = physics.unwrapped.world, twin.unwrapped.world
        assert [o.name for o in wp.objects] == [o.name for o in wk.objects]
        # Localize: bit for bit; Identify/Retrieve re-settle the bin after the target's
        # presentation in physics (the twin writes the settled poses back): within 1 mm
        tol = 1e-9 if task.endswith("Localize-v1") else 1e-3
        np.testing.assert_allclose(wk.object_positions(), wp.object_positions(), atol=tol)
        assert set(obs_p) == set(obs_k)
        # the servos of physics sag a few mrad under gravity; the twin writes exact joints
        np.testing.assert_allclose(obs_k["joints"], obs_p["joints"], atol=0.01)
    physics.close()
    twin.close()


def _occupancy(env, seed):
    obs, _ = env.reset(seed=seed)
    policy = scripted_policy(env)
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return obs["occupied"] > 0.5, info


@pytest.mark.parametrize("seed", [11, 12])
def test_occupancy_agrees_with_physics(seed):
    """Scripted probing of every cell, 3 primitive objects: >= 95 % of cells agree.

    Under ``scenario="ideal"`` (the exact 2 N force guard keeps physics from knocking objects
    over, the twin's assumption). Under the paper's world a probe without a force guard can
    tip a tall object, which the twin cannot follow: benchmarks/results/twin.md measures that.
    """
    world = {"scenario": "ideal"}
    occ_p, _ = _occupancy(_make("TactoFind/Localize-v1", "physics", **world), seed)
    occ_k, info = _occupancy(_make("TactoFind/Localize-v1", "kinematic", **world), seed)
    assert occ_k.any()
    assert np.mean(occ_p == occ_k) >= 0.95, (occ_p.reshape(9, 9) * 1 - occ_k.reshape(9, 9) * 1)
    assert info["displacement"] < 1e-9  # nothing moves in the twin


def test_occupancy_agrees_with_physics_in_the_paper_world_with_a_deflection_guard():
    """In the paper's world with ``deflection_guard`` the servo boxes no longer knock objects
    aside (physics) and stop the descent where they meet one (twin): >= 95 % of cells agree
    (seed 11: 97.5 %; 93.8 % without the guard, when physics moves the objects 3.3 cm)."""
    world = {"deflection_guard": 0.04}
    occ_p, info = _occupancy(_make("TactoFind/Localize-v1", "physics", **world), 11)
    occ_k, _ = _occupancy(_make("TactoFind/Localize-v1", "kinematic", **world), 11)
    assert occ_k.any() and info["displacement"] < 0.005
    assert np.mean(occ_p == occ_k) >= 0.95, (occ_p.reshape(9, 9) * 1 - occ_k.reshape(9, 9) * 1)


def test_probe_stops_on_box_top():
    env = _single(BOX)
    world = env.unwrapped.world
    box = world.object_positions()[0]
    top = box[2] + BOX.size[2]
    for dx, dy in ((0.0, 0.0), (0.01, -0.005)):
        result = world.probe(box[:2] + (dx, dy))
        assert result.stopped_on_contact and not result.force_stop
        assert result.contact.all()  # the tips are together and the top is flat
        assert abs(result.stop_height - top) < 0.001
        # the hand ends lifted back, the tips 0.23 m up, with the robot state written
        assert abs(world.tip_positions()[:, 2].min() - C.TIP_RADIUS - C.SAFE_TIP_HEIGHT) < 1e-3
    # beside the box: down to the table margin, no contact
    miss = world.probe(box[:2] + (0.15 if box[0] < 0 else -0.15, 0.0))
    assert not miss.contact.any() and not miss.stopped_on_contact
    assert abs(miss.stop_height - 0.003) < 1e-6


@pytest.mark.parametrize("deflection_guard", [None, 0.04])
def test_probe_beside_a_tall_box_stops_on_its_servo_only_with_a_guard(deflection_guard):
    """Finger 1's servo boxes land on the top of a 10 cm box whose side the tips pass (the
    physics case of tests/test_sensing.py): a deflection guard stops there, without one the
    twin lets the hand down (physics knocks the box aside)."""
    tall = PrimitiveAsset("twin_tall_box", "box", (0.02, 0.02, 0.05))
    env = _make("TactoFind/Localize-v1", "kinematic", object_set=[tall], num_objects=1,
                deflection_guard=deflection_guard)
    env.reset(seed=5)
    world = env.unwrapped.world
    box = world.object_positions()[0]
    result = world.probe(box[:2] - (0.03, 0.06))
    assert not result.contact.any()
    if deflection_guard is None:
        assert not result.stopped_on_contact and result.stop_height < 0.004
    else:
        assert result.force_stop and result.stop_height > 0.03


def test_tap_reports_points_at_the_cylinder_radius():
    env = _single(CYLINDER)
    world = env.unwrapped.world
    axis = world.object_positions()[0, :2]
    radius = CYLINDER.size[0]
    for level in (0, 4, 8):
        result = world.tap(axis, level)
        assert result.contact.all()
        np.testing.assert_allclose(result.center, axis)
        # the tip sphere (tip center, radius TIP_RADIUS) touches the side: its center lies one
        # tip radius outside the cylinder's radius
        reach = np.linalg.norm(result.tips[:, :2] - axis, axis=1)
        np.testing.assert_allclose(reach, radius + C.TIP_RADIUS, atol=0.001)
        np.testing.assert_allclose(result.tips[:, 2], result.tips[0, 2], atol=0.002)
        # fingers end open, the mount at the level's height
        joints = world.data.qpos[world.hand.finger_qpos]
        np.testing.assert_allclose(joints, np.tile(OPEN, (3, 1)))
        assert abs(world.data.qpos[world.hand.mount_qpos[2]] - level_mount_z(level)) < 1e-9
    above = world.tap(axis, 12)  # above the 10 cm cylinder: the fingers close on nothing
    assert not above.contact.any()


def test_sweep_is_forward_kinematics():
    """The closing sweep's rigid rotation about J1 matches mj_kinematics at the same angle."""
    env = _single(CYLINDER)
    world = env.unwrapped.world
    mount = np.array([0.05, -0.02, 0.2, 0.4])
    frames = world.motion.frames.world(OPEN, mount)
    delta = 0.3
    fingers = np.tile(OPEN, (3, 1))
    fingers[:, 1] += delta
    world.motion.set_hand(mount, fingers)
    for f in range(3):
        a, u = frames["anchor"][f], frames["axis"][f]
        tip = a + axis_rotation(u, delta) @ (frames["tips"][f] - a)
        np.testing.assert_allclose(tip, world.data.site_xpos[world.hand.tip_sites[f]], atol=1e-9)
    assert CLOSED_J1 > OPEN[1]


def test_grasp_rule_lifts_a_caged_cylinder():
    env = _single(CYLINDER)
    world = env.unwrapped.world
    axis = world.object_positions()[0, :2]
    result = world.grasp(axis, 3)
    assert result.caged and result.lifted.tolist() == [True]  # vertical sides hold
    assert result.contact.all()
    too_high = world.grasp(axis, 12)
    assert not too_high.caged and not too_high.lifted.any()


def test_grasp_rule_follows_the_surface_tilt():
    """A ball held below its equator (surfaces facing down) lifts; gripped on its upper
    half (surfaces facing up, beyond what friction 0.5 allows) it slips out."""
    env = _single(BALL)
    world = env.unwrapped.world
    center = world.object_positions()[0, :2]
    below = world.grasp(center, 1)
    above = world.grasp(center, 5)
    assert below.caged and below.lifted.tolist() == [True]
    assert above.caged and above.lifted.tolist() == [False]


def test_refuses_joint_control_and_grasp_task():
    with pytest.raises(ValueError, match="kinematic"):
        gym.make("TactoFind/Grasp-v1", fidelity="kinematic", object_set="primitives")
    with pytest.raises(ValueError, match="kinematic"):
        gym.make("TactoFind/Localize-v1", fidelity="kinematic", control="joint",
                 object_set="primitives")
    env = _single(BOX)
    with pytest.raises(RuntimeError, match="primitive macro actions only"):
        env.unwrapped.world.joint_step(np.zeros(13))


def test_never_steps_physics_in_macro_actions(monkeypatch):
    env = _make("TactoFind/Identify-v1", "kinematic")
    env.reset(seed=3)

    def forbidden(*args, **kwargs):
        raise AssertionError("mj_step called by the kinematic twin")

    monkeypatch.setattr(mujoco, "mj_step", forbidden)
    base = env.unwrapped
    t0 = base.data.time
    for action in (base.action_layout.encode("tap", 0, 0), base.action_layout.encode("tap", 1, 2)):
        env.step(action)
    assert base.data.time > t0  # the clock advances by the estimated action time


def test_check_env_kinematic_localize():
    env = _make("TactoFind/Localize-v1", "kinematic")
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env, warn=True)


def test_same_seed_same_trajectory():
    """Two twins on one seed step identically under the scripted policy (Retrieve: probes,
    taps, a grasp)."""
    runs = []
    for _ in range(2):
        env = _make("TactoFind/Retrieve-v1", "kinematic")
        obs, _ = env.reset(seed=21)
        policy = scripted_policy(env, variant="geometric")  # no torch encoder: quick
        trace = []
        while True:
            action, _ = policy.predict(obs)
            obs, reward, terminated, truncated, info = env.step(action)
            trace.append((int(action), float(reward), obs["tip_pos"].copy()))
            if terminated or truncated:
                break
        runs.append((trace, info["is_success"]))
    (a, success_a), (b, success_b) = runs
    assert success_a == success_b and len(a) == len(b)
    for (act_a, rew_a, tip_a), (act_b, rew_b, tip_b) in zip(a, b, strict=True):
        assert act_a == act_b and rew_a == rew_b
        np.testing.assert_array_equal(tip_a, tip_b)


@pytest.mark.parametrize("split", ["train", "test"])
def test_skipped_ray_calls_give_the_cast_heights(split):
    """RayCaster skips the ray call for footprints no object's bounding sphere reaches: every
    probe and tap footprint over the bin, walls included, reads the same heights as casting."""
    from tactofind_envs.world.kinematic_geometry import RayCaster

    env = gym.make("TactoFind/Localize-v1", fidelity="kinematic", object_split=split,
                   num_objects=5, scenario="clutter")
    base = env.unwrapped
    skipped = 0
    for seed in (0, 1):
        env.reset(seed=seed)
        world = base.world
        walls = [world.model.geom(n).id for n in C.BIN_WALL_GEOMS]
        cast_all = RayCaster(world.model, world.data, walls)  # no geoms to check: casts all
        assert world.motion.rays.object_geoms is not None and cast_all.object_geoms is None
        xs = np.linspace(-0.27, 0.27, 19)
        for pose in (world.motion.frames.world(np.array(C.PROBE_FINGER_POSE, float), (0, 0, 0.3, 0)),
                     world.motion.frames.world(OPEN, (0, 0, 0.3, 0.7))):
            for name in ("points", "tip_points"):
                for x in xs:
                    for y in xs:
                        xy = pose[name][:, :2] + (x, y)
                        got = world.motion.rays.heights(xy)
                        np.testing.assert_array_equal(got, cast_all.heights(xy))
                        skipped += not world.motion.rays._any_near(xy.min(axis=0), xy.max(axis=0))
    assert skipped > 0
    env.close()
