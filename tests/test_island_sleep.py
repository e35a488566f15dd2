"""Island sleeping (world setting ``island_sleep``, on by default): objects at rest stop being
simulated, wake on the first touch, and a touched scene behaves as it does with every body awake."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs import constants as C


def _world(island_sleep: bool, seed: int = 3):
    env = gym.make("TactoFind/Localize-v1", num_objects=3, island_sleep=island_sleep).unwrapped
    env.reset(seed=seed)
    return env, env.world


def _object_trees(world) -> np.ndarray:
    return np.array([world.model.body_treeid[o.body] for o in world.scene.objects])


def test_resting_objects_sleep_and_the_hand_never_does():
    env, world = _world(True)
    world.hover((0.0, 0.0))  # some simulated time with nothing touched
    awake = world.data.tree_awake
    assert not awake[_object_trees(world)].any(), "resting objects are still simulated"
    assert awake[world.model.body_treeid[world.model.body(C.MOUNT_Z_BODY).id]]  # the hand's tree
    env.close()


def test_without_island_sleep_every_object_stays_awake():
    env, world = _world(False)
    world.hover((0.0, 0.0))
    assert world.data.tree_awake[_object_trees(world)].all()
    env.close()


def test_a_sleeping_object_wakes_on_the_first_touch():
    env, world = _world(True)
    target = world.object_positions()[0, :2]
    trees = _object_trees(world)
    woke = []

    def watch():
        if world.data.tree_awake[trees[0]]:
            woke.append(world.data.time)

    world.hover(target)
    assert not world.data.tree_awake[trees[0]], "the object was awake before the touch"
    world.controller.on_substep = watch
    result = world.probe(target)
    assert result.contact.any(), "the probe above the object did not touch it"
    assert woke, "the touched object never woke"
    env.close()


@pytest.mark.parametrize("seed", [3, 4])
def test_a_probe_on_an_object_ends_as_with_every_body_awake(seed):
    """The same probe on the same scene: the same contact reading, the tips within 1 mm and the
    touched object within 2 mm of where the all-awake world leaves them."""
    results = {}
    for island_sleep in (False, True):
        env, world = _world(island_sleep, seed)
        target = world.object_positions()[0, :2]
        result = world.probe(target)
        results[island_sleep] = (result.contact, result.tips, world.object_positions()[0])
        env.close()
    (c0, t0, p0), (c1, t1, p1) = results[False], results[True]
    np.testing.assert_array_equal(c0, c1)
    assert np.abs(t0 - t1).max() < 1e-3
    assert np.linalg.norm(p0 - p1) < 2e-3


def test_static_objects_sit_where_they_are_placed_with_sleeping_on():
    # Static objects are bodies welded to the world, placed by rewriting model.body_pos; with
    # island sleeping enabled MuJoCo would never recompute their poses (their geoms stayed
    # where the model was compiled, and Identify-v1 tapped empty space), so a static world
    # runs with sleeping off whatever island_sleep says.
    env = gym.make("TactoFind/Identify-v1", static_objects=True, object_split="val")
    assert env.unwrapped.config["island_sleep"] is True
    env.reset(seed=3001)
    world = env.unwrapped.world
    objects = world.bin_scene.compiled.objects

    def placed():
        return np.array([world.model.body_pos[o.body] for o in objects])

    np.testing.assert_allclose(world.object_positions(), placed() + _com_offsets(world), atol=1e-9)
    world.present_alone(0)
    np.testing.assert_allclose(world.data.xpos[objects[0].body], [0.0, 0.0, placed()[0, 2]],
                               atol=1e-9)
    env.close()


def _com_offsets(world) -> np.ndarray:
    """Each object's center of mass relative to its body frame, in the world frame."""
    return np.array([world.data.xipos[o.body] - world.data.xpos[o.body]
                     for o in world.bin_scene.compiled.objects])
