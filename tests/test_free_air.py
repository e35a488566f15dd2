"""Free-air fast-forward (tactofind_envs.world.free_air): jumping across empty air reproduces
stepping. The hand state at every first contact agrees within 1e-9 m, whole episodes keep every
probe result, a false contact that arrives mid-jump stops the move at the same substep, and a
jump never starts near a surface, with an object awake, or while anything watches substeps."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind_envs.world import free_air
from tactofind_policies import scripted_policy

CELLS = [(x, y) for x in (-0.12, -0.04, 0.04, 0.12) for y in (-0.1, 0.0, 0.1)]
AT_CONTACT = 1e-9  # m: the bound on the hand state at first contact


def _probes(fast_forward: bool, seed: int, cells=CELLS, **keywords):
    """Probe ``cells`` in a fresh scene: per probe (contacts, tips at contact, qpos after,
    clock after), and the substeps the world jumped."""
    env = gym.make("TactoFind/Localize-v1", fast_forward=fast_forward, **keywords)
    env.reset(seed=seed)
    world = env.unwrapped.world
    results = []
    for xy in cells:
        r = world.probe(xy)
        # the tips as forward kinematics has them now (what the next observation reads)
        kinematics = np.concatenate([world.hand.tip_positions(world.data).ravel(),
                                     world.data.qpos])
        results.append((r.contact.copy(), r.tips.copy(), kinematics, world.data.time))
    jumped, total = world.motion.controller.jumped_substeps, world.motion.controller.substeps
    env.close()
    return results, jumped, total


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_jumped_probes_touch_where_stepped_ones_do(seed):
    stepped, none_jumped, _ = _probes(False, seed)
    jumped, skipped, total = _probes(True, seed)
    assert none_jumped == 0
    assert skipped > 0.6 * total  # most of a probe crosses empty air
    touched = 0
    for (contact, tips, qpos, clock), (contact_j, tips_j, qpos_j, clock_j) in zip(
            stepped, jumped, strict=True):
        assert np.array_equal(contact, contact_j)
        touched += contact.any()
        np.testing.assert_allclose(tips_j, tips, rtol=0, atol=AT_CONTACT)
        np.testing.assert_allclose(qpos_j, qpos, rtol=0, atol=AT_CONTACT)
        assert clock_j == pytest.approx(clock, abs=1e-9)
    assert touched >= 3  # the comparison covers real contacts, not only empty cells


@pytest.mark.parametrize("scenario", ["ideal", "hard"])
def test_jumps_agree_in_every_sensing_world(scenario):
    """Ideal: a reading every substep and a noiseless force guard; hard: misses, false
    contacts and tip noise, drawn as when stepping."""
    cells = CELLS[::3]
    stepped, _, _ = _probes(False, 21, cells, scenario=scenario)
    jumped, skipped, _ = _probes(True, 21, cells, scenario=scenario)
    assert skipped > 0
    for (contact, tips, *_), (contact_j, tips_j, *_) in zip(stepped, jumped, strict=True):
        assert np.array_equal(contact, contact_j)
        np.testing.assert_allclose(tips_j, tips, rtol=0, atol=AT_CONTACT)


def test_a_false_contact_mid_jump_stops_the_move_at_the_same_substep():
    """At this rate a probe's descent meets several false readings in free air: each stops
    the jumping descent exactly where it stops the stepped one."""
    keywords = dict(false_contact_rate=0.01, num_objects=1)
    stepped, _, _ = _probes(False, 5, CELLS[:4], **keywords)
    jumped, skipped, _ = _probes(True, 5, CELLS[:4], **keywords)
    assert skipped > 0
    stops = [clock for *_, clock in stepped]
    assert [clock for *_, clock in jumped] == pytest.approx(stops, abs=1e-9)
    for (contact, tips, qpos, _), (contact_j, tips_j, qpos_j, _) in zip(stepped, jumped,
                                                                          strict=True):
        assert np.array_equal(contact, contact_j)
        np.testing.assert_allclose(tips_j, tips, rtol=0, atol=AT_CONTACT)
        np.testing.assert_allclose(qpos_j, qpos, rtol=0, atol=AT_CONTACT)


def test_a_whole_episode_keeps_every_probe_result():
    traces = []
    for fast_forward in (False, True):
        env = gym.make("TactoFind/Localize-v1", object_set="primitives", num_objects=1,
                       fast_forward=fast_forward)
        policy = scripted_policy(env)
        obs, _ = env.reset(seed=3)
        trace = []
        while True:
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            trace.append((int(action), tuple(obs["contact"])))
            if terminated or truncated:
                break
        traces.append((trace, info["center_error"]))
        env.close()
    (stepped, error), (jumped, error_j) = traces
    assert jumped == stepped
    assert error_j == pytest.approx(error, abs=1e-9)


def _world_at_rest(**keywords):
    env = gym.make("TactoFind/Localize-v1", **keywords)
    env.reset(seed=7)
    return env, env.unwrapped.world


def test_the_clearance_is_the_distance_along_the_motion():
    """Above an object, straight down: the clearance is the measured gap less the margin; up,
    nothing is in the way within reach."""
    env, world = _world_at_rest(num_objects=1, object_set="primitives")
    model, data, hand = world.model, world.data, world.hand
    center = world.object_positions()[0]
    world.motion.move_mount((center[0], center[1], world.motion.mount_position()[2]))
    mujoco.mj_forward(model, data)
    checks = world.bin_scene.free_air
    down = checks.clearance(np.array([0.0, 0.0, -1.0]), 1.0)
    gap = min(mujoco.mj_geomDistance(model, data, int(h), int(o), 1.0, None)
              for h, o in checks.pairs)
    assert 0.0 < down <= gap - free_air.MARGIN + 1e-12
    tips_above_table = hand.tip_positions(data)[:, 2].min()
    assert down < tips_above_table  # the object, not the table, limits the descent
    assert checks.clearance(np.array([0.0, 0.0, 1.0]), 0.05) == 0.05
    env.close()


def test_no_jump_with_an_object_awake_or_a_transient():
    env, world = _world_at_rest(num_objects=1, object_set="primitives")
    checks, data = world.bin_scene.free_air, world.data
    assert not checks.steady((0.0, 0.0, 0.0))  # just after reset the hand still settles
    world.motion.hold(0.5)
    assert checks.steady((0.0, 0.0, 0.0))  # settled: every object asleep, the hand at rest
    data.qvel[world.hand.dof_adr[5]] = 1e-3  # a finger joint still swinging
    assert not checks.steady((0.0, 0.0, 0.0))
    data.qvel[world.hand.dof_adr[5]] = 0.0
    assert not checks.steady((0.0, 0.0, -0.02))  # the mount is not moving at that speed
    mujoco.mj_forward(world.model, data)
    world.set_island_sleep(False)  # awake objects must be at rest
    obj = world.scene.objects[0]
    data.qvel[obj.dof + 2] = -0.01
    assert not checks.steady((0.0, 0.0, 0.0))
    env.close()


def test_nothing_jumps_when_off_or_watched():
    _, jumped, _ = _probes(False, 11, CELLS[:2])
    assert jumped == 0
    env = gym.make("TactoFind/Localize-v1", num_objects=1, object_set="primitives")
    frames = []
    env.unwrapped.world.substep_callback = lambda: frames.append(1)  # a video recorder
    env.reset(seed=11)
    frames.clear()  # the reset's settle
    env.unwrapped.world.probe(CELLS[0])
    assert env.unwrapped.world.motion.controller.jumped_substeps == 0
    controller = env.unwrapped.world.motion.controller
    assert controller.substeps > 1000 and len(frames) == controller.substeps
    env.close()


def test_fast_forward_is_a_world_setting_on_by_default():
    env = gym.make("TactoFind/Localize-v1", object_set="primitives")
    assert env.unwrapped.config["fast_forward"] is True
    env.close()
    with pytest.raises(ValueError, match="fast_forward"):
        gym.make("TactoFind/Localize-v1", object_set="primitives", fast_forward="yes")


def test_a_move_that_ends_on_a_jump_leaves_kinematics_as_stepping_does():
    """Ideal world (instant stop) with false contacts: a descent that a false reading stops at
    the end of a jump returns at once, and what the next action reads of the hand (forward
    kinematics) is what stepping leaves."""
    ended_on_a_jump = 0
    for seed in range(6):
        after = []
        for fast_forward in (False, True):
            env = gym.make("TactoFind/Localize-v1", scenario="ideal", false_contact_rate=0.002,
                           num_objects=1, object_set="primitives", fast_forward=fast_forward)
            env.reset(seed=seed)
            world = env.unwrapped.world
            controller = world.motion.controller
            world.motion.move_mount((0.15, 0.15, world.motion.mount_position()[2]))
            result = world.motion.descend()
            jumped_last = controller._last_jump_end == controller.substeps
            after.append((world.hand.tip_positions(world.data).copy(), result.tips.copy(),
                          world.data.time, jumped_last))
            env.close()
        (tips, at, clock, _), (tips_j, at_j, clock_j, jumped_last) = after
        ended_on_a_jump += jumped_last
        np.testing.assert_allclose(tips_j, tips, rtol=0, atol=AT_CONTACT)
        np.testing.assert_allclose(at_j, at, rtol=0, atol=AT_CONTACT)
        assert clock_j == pytest.approx(clock, abs=1e-9)
    assert ended_on_a_jump > 0  # the case this test is about happened


def test_untouched_frames_take_the_sensing_models_short_path_to_the_same_readings(monkeypatch):
    """A jump's frames carry no force: with nothing to draw the sensing model skips its
    classifier, and every reading, clock and stop is as through the full path."""
    runs = []
    for short in (True, False):
        monkeypatch.setattr(free_air.JumpReadout, "untouched", short)
        results, jumped, _ = _probes(True, 12, CELLS[:3], contact_debounce=2)
        runs.append((results, jumped))
    (short, jumped_short), (full, jumped_full) = runs
    assert jumped_short == jumped_full > 0
    for (contact, tips, state, clock), (contact_f, tips_f, state_f, clock_f) in zip(
            short, full, strict=True):
        assert np.array_equal(contact, contact_f) and clock == clock_f
        assert np.array_equal(tips, tips_f) and np.array_equal(state, state_f)
