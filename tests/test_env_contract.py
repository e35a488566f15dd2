"""The contract matrix: every registered task id x both control modes.

Default run: short primitive rollouts (a macro action runs ~50-80 ms of wall time), full-length
joint rollouts; ``-m slow`` repeats the primitive cases at full length (100 steps) and runs the
long rollouts that must move every single observation entry.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tactofind_envs
from tactofind_envs import constants as C

TASK_IDS = tactofind_envs.TASK_IDS
CONTROLS = ("primitive", "joint")
MATRIX = [(t, c) for t in TASK_IDS for c in CONTROLS]
IDS = [f"{t.split('/')[1]}-{c}" for t, c in MATRIX]
ROBOT_KEYS = ("tip_pos", "contact", "contact_area", "joints")
# Keys that are constant within an episode by design: K, given as the paper does.
EPISODE_CONSTANTS = ("num_objects",)
FAST = dict(object_set="primitives")


def _make(task_id, control, **kwargs):
    return gym.make(task_id, control=control, **FAST, **kwargs)


def _policy(env, control, rng):
    """Random actions; primitive ones drawn among the valid (masked) macro actions, joint ones
    with a downward bias on the mount so the hand reaches objects and the table."""
    if control == "primitive":
        mask = np.asarray(env.unwrapped.action_masks(), bool)
        return int(rng.choice(np.flatnonzero(mask)))
    action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
    action[2] = rng.uniform(-1.0, 0.3)
    return action


def _equal_obs(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        assert a[k].tobytes() == b[k].tobytes(), k


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_default_construction(task_id, control):
    """``gym.make(id)`` with the default object set (the committed meshes) works."""
    env = gym.make(task_id, control=control)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_checkers(task_id, control):
    env = _make(task_id, control)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env, warn=True)
    env.close()


def _rollout_pair(task_id, control, steps, episode_steps):
    a = _make(task_id, control, max_episode_steps=episode_steps)
    b = _make(task_id, control, max_episode_steps=episode_steps)
    oa, _ = a.reset(seed=123)
    ob, _ = b.reset(seed=123)
    _equal_obs(oa, ob)
    rng = np.random.default_rng(5)
    boundaries = 0
    for _ in range(steps):
        action = _policy(a, control, rng)
        ra = a.step(action)
        rb = b.step(action)
        _equal_obs(ra[0], rb[0])
        assert ra[1:4] == rb[1:4]
        if ra[2] or ra[3]:
            boundaries += 1
            oa, _ = a.reset()
            ob, _ = b.reset()
            _equal_obs(oa, ob)
    a.close()
    b.close()
    return boundaries


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_same_seed_same_trajectory(task_id, control):
    if control == "primitive":  # short episodes so the comparison crosses boundaries
        boundaries = _rollout_pair(task_id, control, 12, 5)
    else:
        boundaries = _rollout_pair(task_id, control, 100, 40)
    assert boundaries >= 2


@pytest.mark.slow
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_same_seed_same_trajectory_100_primitive_steps(task_id):
    assert _rollout_pair(task_id, "primitive", 100, 30) >= 2


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_pickle_round_trip(task_id, control):
    env = _make(task_id, control)
    env.reset(seed=0)
    for obj in (env, env.unwrapped):
        clone = pickle.loads(pickle.dumps(obj))
        obs, _ = clone.reset(seed=1)
        assert clone.observation_space.contains(obs)
        step = clone.step(clone.action_space.sample())
        assert clone.observation_space.contains(step[0])
        clone.close()
    env.close()


def _vec_rollout(task_id, control, steps):
    envs = gym.make_vec(
        task_id, num_envs=2, vectorization_mode="async",
        vector_kwargs={"shared_memory": False}, control=control, **FAST,
    )
    obs, _ = envs.reset(seed=7)
    envs.action_space.seed(7)
    if control == "primitive":
        masks = envs.call("action_masks")
        assert len(masks) == 2 and all(len(m) == envs.single_action_space.n for m in masks)
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and terminated.shape == (2,)
        assert envs.observation_space.contains(obs)
    envs.close()


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_make_vec_async(task_id, control):
    _vec_rollout(task_id, control, 6 if control == "primitive" else 100)


@pytest.mark.slow
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_make_vec_async_100_primitive_steps(task_id):
    _vec_rollout(task_id, "primitive", 100)


def _constant_entries(task_id, control, steps, seed=0):
    env = _make(task_id, control)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    low = {k: v.copy() for k, v in obs.items()}
    high = {k: v.copy() for k, v in obs.items()}
    if control == "primitive" and task_id.endswith("Retrieve-v1"):
        # Candidate memory fills only after the whole map is probed and clustered: drive the
        # scripted pipeline into its tapping phase first, then go on at random.
        from tactofind_policies import scripted_policy

        policy = scripted_policy(env)
        for _ in range(env.unwrapped.grid.num_cells + 8):
            obs, _, _, _, _ = env.step(policy.predict(obs)[0])
            for k, v in obs.items():
                np.minimum(low[k], v, out=low[k])
                np.maximum(high[k], v, out=high[k])
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(_policy(env, control, rng))
        for k, v in obs.items():
            np.minimum(low[k], v, out=low[k])
            np.maximum(high[k], v, out=high[k])
        if terminated or truncated:
            obs, _ = env.reset()
    # Per-episode memory (the target's touch sequence) changes only between episodes: include
    # the first observation of a second, differently seeded episode.
    obs, _ = env.reset(seed=seed + 1)
    for k, v in obs.items():
        np.minimum(low[k], v, out=low[k])
        np.maximum(high[k], v, out=high[k])
    env.close()
    return {k: np.flatnonzero(low[k] == high[k]) for k in obs}


@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_no_constant_observation_entry_short(task_id, control):
    """Robot entries all move in a short rollout; every task key moves somewhere."""
    const = _constant_entries(task_id, control, 15 if control == "primitive" else 800)
    for key in ROBOT_KEYS:
        assert const[key].size == 0, f"{key}: constant entries {const[key]}"
    env_space = _make(task_id, control).observation_space
    for key, idx in const.items():
        if key in ROBOT_KEYS or key in EPISODE_CONSTANTS:
            continue
        size = int(np.prod(env_space[key].shape))
        print(f"{task_id} {control} {key}: {idx.size}/{size} entries constant over the short run")
        assert idx.size < size, f"{key} never changed"


@pytest.mark.slow
@pytest.mark.parametrize("task_id,control", MATRIX, ids=IDS)
def test_no_constant_observation_entry_long(task_id, control):
    const = _constant_entries(task_id, control, 600 if control == "primitive" else 8000)
    bad = {k: v.tolist() for k, v in const.items() if v.size and k not in EPISODE_CONSTANTS}
    assert not bad, f"entries constant over a long random rollout: {bad}"


@pytest.mark.parametrize("task_id", TASK_IDS)
def test_render_rgb_array_size(task_id):
    env = gym.make(task_id, render_mode="rgb_array", width=96, height=64, **FAST)
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (64, 96, 3) and image.dtype == np.uint8
    assert image.std() > 0
    env.close()


@pytest.mark.parametrize("task_id", TASK_IDS)
def test_action_masks_primitive(task_id):
    env = _make(task_id, "primitive")
    env.reset(seed=0)
    mask = np.asarray(env.unwrapped.action_masks())
    assert mask.dtype == bool and mask.shape == (env.action_space.n,)
    assert mask.any()
    env.close()


@pytest.mark.parametrize("task_id", TASK_IDS)
def test_joint_space_is_box_minus_one_one(task_id):
    env = _make(task_id, "joint")
    assert isinstance(env.action_space, gym.spaces.Box)
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()
    obs, _ = env.reset(seed=0)
    assert isinstance(env.observation_space, gym.spaces.Dict)
    for key, space in env.observation_space.spaces.items():
        assert isinstance(space, gym.spaces.Box) and len(space.shape) == 1, key
    assert set(ROBOT_KEYS) <= set(obs)
    assert obs["contact"].shape == (C.NUM_FINGERS,)
    env.close()


def test_retrieve_last_primitive_tells_a_tap_from_the_relocalization_after_it():
    """After a touched tap the contact reading stays on through the relocalization that follows;
    only ``last_primitive`` tells the two apart. An invalid action clears it; joint control has
    no such key."""
    from tactofind_envs.tasks.retrieve import PRIMITIVES
    from tactofind_policies import scripted_policy

    env = _make("TactoFind/Retrieve-v1", "primitive", fidelity="kinematic")
    layout = env.unwrapped.action_layout
    obs, _ = env.reset(seed=3)
    assert not obs["last_primitive"].any()
    policy, seen = scripted_policy(env), {}
    for _ in range(200):
        action = int(policy.predict(obs)[0])
        name = layout.decode(action)[0]
        previous = obs
        obs, _, terminated, _, _ = env.step(action)
        assert obs["last_primitive"].tolist() == [float(p == name) for p in PRIMITIVES]
        if name == "relocalize" and "relocalize" not in seen:
            seen["relocalize"] = True
            assert previous["contact"].any() and (obs["contact"] == previous["contact"]).all()
            assert previous["last_primitive"][PRIMITIVES.index("tap")] == 1.0
        if terminated:
            break
    assert seen, "the scripted pipeline never relocalized"
    env.reset(seed=3)
    obs, *_ = env.step(layout.encode("tap", 0, 0))  # before any cluster: invalid, a no-op
    assert not obs["last_primitive"].any()
    joint = _make("TactoFind/Retrieve-v1", "joint")
    assert "last_primitive" not in joint.observation_space.spaces
    env.close()
    joint.close()
