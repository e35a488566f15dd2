"""Scene assembly: placements never overlap and stay in the bin, objects come to rest, physics
randomisation edits the model in place, compiled scenes are cached per object set (each env
still gets its own model), and a joint step advances exactly ``dt`` of physics. Speed is
measured by benchmarks/speed.py and benchmarks/task_speed.py, not here."""

from __future__ import annotations

import itertools
from collections import Counter

import mujoco
import numpy as np
import pytest

from tactofind_envs import constants as C
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world import scene
from tactofind_envs.world.primitives import default_primitives

PRIMS = default_primitives()


@pytest.mark.parametrize("k", [1, 3, 5])
def test_placements_never_overlap_and_stay_inside(k):
    for seed in range(200):
        rng = np.random.default_rng(seed)
        assets = [PRIMS[i] for i in rng.permutation(len(PRIMS))[:k]]
        placements = scene.sample_placements(rng, assets, gap=0.02)
        assert len(placements) == k
        for p in placements:
            assert np.abs(p.pos[:2]).max() + p.radius_xy <= C.BIN_HALF_SIZE - scene.WALL_CLEARANCE + 1e-12
            assert p.pos[2] > 0
            assert np.linalg.norm(p.quat) == pytest.approx(1.0)
        for a, b in itertools.combinations(placements, 2):
            gap = np.hypot(*(a.pos[:2] - b.pos[:2])) - a.radius_xy - b.radius_xy
            assert gap > 0.02, (seed, gap)


def _penetration(data) -> float:
    if data.ncon == 0:
        return 0.0
    return float(max(0.0, -data.contact.dist[: data.ncon].min()))


def _object_pairs_in_contact(model, data, sc) -> list:
    geom_obj = {int(g): k for k, o in enumerate(sc.objects) for g in o.geoms}
    pairs = []
    for i in range(data.ncon):
        g0, g1 = (int(g) for g in data.contact.geom[i])
        if g0 in geom_obj and g1 in geom_obj and geom_obj[g0] != geom_obj[g1]:
            pairs.append((geom_obj[g0], geom_obj[g1]))
    return pairs


def _check_rest(env, label):
    sc = env.world.scene
    speeds = []
    for o in sc.objects:
        v = env.data.qvel[o.dof : o.dof + 6]
        speeds.append((np.linalg.norm(v[:3]), np.linalg.norm(v[3:])))
    pen = _penetration(env.data)
    assert pen < 0.001, f"{label}: penetration {pen * 1e3:.2f} mm after settling"
    assert not _object_pairs_in_contact(env.model, env.data, sc), label
    for pos in env.world.object_positions():
        assert np.abs(pos[:2]).max() < C.BIN_HALF_SIZE, label
    lin = max(s[0] for s in speeds)
    ang = max(s[1] for s in speeds)
    assert lin < 0.01 and ang < 0.2, f"{label}: still moving ({lin:.4f} m/s, {ang:.3f} rad/s)"
    return pen, lin, ang


def test_placed_objects_touch_nothing_before_settling():
    env = LocalizeEnv(object_set="primitives", num_objects=5)
    for seed in range(10):
        env.reset(seed=seed)
        # Re-place the drawn poses and look at the contacts before any physics step.
        mujoco.mj_resetData(env.model, env.data)
        scene.apply_placements(env.world.scene, env.data, env.world.placements)
        env.world.hand.set_home(env.data)
        mujoco.mj_forward(env.model, env.data)
        assert env.data.ncon == 0, f"seed {seed}: {env.data.ncon} contacts at placement"
    env.close()


def test_objects_come_to_rest_primitives():
    env = LocalizeEnv(object_set="primitives", num_objects=5)
    worst = (0.0, 0.0, 0.0)
    for seed in range(10):
        env.reset(seed=seed)
        worst = np.maximum(worst, _check_rest(env, f"seed {seed}"))
    print(f"primitives after settling: max penetration {worst[0] * 1e3:.3f} mm, "
          f"max speed {worst[1]:.2e} m/s, {worst[2]:.2e} rad/s")
    env.close()


def test_objects_come_to_rest_mesh_set():
    env = LocalizeEnv(object_split="train", num_objects=1)
    worst = (0.0, 0.0, 0.0)
    for seed in range(6):
        env.reset(seed=seed)
        worst = np.maximum(worst, _check_rest(env, f"seed {seed} {[a.name for a in env.world.objects]}"))
    print(f"mesh set after settling: max penetration {worst[0] * 1e3:.3f} mm, "
          f"max speed {worst[1]:.2e} m/s, {worst[2]:.2e} rad/s")
    env.close()


def test_friction_and_mass_randomised_without_recompiling():
    env = LocalizeEnv(object_set="primitives", num_objects=3, friction=0.3, mass_range=(0.05, 0.4))
    names = [a.name for a in PRIMS[:3]]
    env.reset(seed=0, options={"objects": names})
    model = env.model
    bodies = [o.body for o in env.world.scene.objects]
    geoms = np.concatenate([o.geoms for o in env.world.scene.objects])
    masses = env.model.body_mass[bodies].copy()
    ratio = env.model.body_inertia[bodies] / env.world.bin_scene.base_inertia
    np.testing.assert_allclose(ratio, np.repeat((masses / env.world.bin_scene.base_mass)[:, None], 3, axis=1))
    assert ((masses >= 0.05) & (masses <= 0.4)).all()
    np.testing.assert_array_equal(env.model.geom_friction[geoms, 0], 0.3)
    for seed in (1, 2, 3):
        env.reset(seed=seed, options={"objects": names})
        assert env.model is model  # same model object: edited, not recompiled
        new = env.model.body_mass[bodies]
        assert not np.array_equal(new, masses)
        assert ((new >= 0.05) & (new <= 0.4)).all()
        masses = new.copy()
    # A different set of objects switches to another compiled model.
    env.reset(seed=4, options={"objects": [a.name for a in PRIMS[2:5]]})
    assert env.model is not model
    env.close()


def test_same_seed_same_masses_and_poses():
    a = LocalizeEnv(object_set="primitives", mass_range=(0.1, 0.3))
    b = LocalizeEnv(object_set="primitives", mass_range=(0.1, 0.3))
    a.reset(seed=11)
    b.reset(seed=11)
    np.testing.assert_array_equal(a.model.body_mass, b.model.body_mass)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)


def test_compiled_scenes_are_cached_per_object_set(monkeypatch):
    """A set of objects is compiled once: going back to an earlier set reuses its compiled scene,
    and staying on the same set keeps the env's model object (edited, not recompiled)."""
    builds = []
    build_spec = scene._build_spec

    def counting(assets, static):
        builds.append(tuple(a.name for a in assets))
        return build_spec(assets, static)

    env = LocalizeEnv(object_set="primitives", num_objects=3)
    scene._compile_cached.cache_clear()
    monkeypatch.setattr(scene, "_build_spec", counting)
    combos = [[a.name for a in c] for c in itertools.combinations(PRIMS, 3)][:4]
    seed = 100
    for _ in range(3):  # three rounds over the same four object sets
        for names in combos:
            env.reset(seed=seed, options={"objects": names})
            model = env.model
            env.reset(seed=seed + 1, options={"objects": names})
            assert env.model is model, names
            seed += 2
    # Each of the four sets compiled exactly once over the three rounds.
    assert Counter(map(frozenset, builds)) == Counter(map(frozenset, combos)), builds
    env.close()


def test_cached_scene_gives_each_env_its_own_model():
    """Two envs on the same object set share the compiled scene but not the model: physics
    randomisation in one leaves the other's model untouched."""
    names = [a.name for a in PRIMS[:3]]
    a = LocalizeEnv(object_set="primitives", num_objects=3, friction=0.2)
    b = LocalizeEnv(object_set="primitives", num_objects=3, friction=0.9)
    a.reset(seed=0, options={"objects": names})
    b.reset(seed=0, options={"objects": names})
    assert a.model is not b.model
    geoms = np.concatenate([o.geoms for o in a.world.scene.objects])
    np.testing.assert_array_equal(a.model.geom_friction[geoms, 0], 0.2)
    np.testing.assert_array_equal(b.model.geom_friction[geoms, 0], 0.9)
    a.close()
    b.close()


@pytest.mark.parametrize("kwargs", [{"object_set": "primitives", "num_objects": 3},
                                    {"object_split": "train", "num_objects": 1}],
                         ids=["primitives-K3", "mesh-K1"])
def test_joint_step_advances_dt_of_physics_with_contacts(kwargs):
    """Each joint-control step runs frame_skip physics substeps (``dt`` of simulated time), also
    while the hand sinks into the bin and touches things."""
    env = LocalizeEnv(control="joint", **kwargs)
    env.reset(seed=0)
    assert env.dt == pytest.approx(env.frame_skip * env.model.opt.timestep)
    rng = np.random.default_rng(0)
    touched = 0
    for _ in range(100):
        action = rng.uniform(-1, 1, 13).astype(np.float32)
        action[2] = rng.uniform(-1.0, 0.2)  # sink into the bin, touching things
        before = env.data.time
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
        assert env.data.time - before == pytest.approx(env.dt, rel=1e-9)
        touched += int(obs["contact"].any())
    assert touched > 0, "the hand never touched anything"
    env.close()


def test_hard_scenario_light_objects_present_without_diverging():
    """Regression (found on a table seed): a 49 g bottle lying on its side, parked while the
    target is presented, spun up under implicitfast until MuJoCo diverged. The hard scenario
    integrates Coriolis forces, so the reset succeeds and the bin comes to rest. Seed
    1,000,002 is the first Table VI seed whose reset diverges under implicitfast
    (benchmarks/integrators.py)."""
    import gymnasium as gym
    import mujoco

    import tactofind_envs  # noqa: F401

    env = gym.make("TactoFind/Retrieve-v1", scenario="hard", object_split="val").unwrapped
    assert env.config["integrator"] == "implicit"
    env.reset(seed=1_000_002)
    world = env.world
    assert world.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICIT
    object_dofs = np.concatenate([np.arange(o.dof, o.dof + 6) for o in world.scene.objects])
    assert np.abs(world.data.qvel[object_dofs]).max() < 0.05, "the bin is not at rest"
    env.close()


def test_integrator_keyword_reaches_the_model():
    import mujoco

    env = LocalizeEnv(object_set="primitives", integrator="implicit")
    env.reset(seed=3)
    assert env.world.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICIT
    assert LocalizeEnv(object_set="primitives").config["integrator"] == "implicitfast"
