"""Bad input: clear ValueErrors naming the parameter and its valid range; NaN actions rejected,
out-of-range Box actions clipped; step before reset; a physics blow-up truncates the episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world.primitives import PrimitiveAsset

FAST = dict(object_set="primitives")


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
@pytest.mark.parametrize(
    "kwargs,words",
    [
        ({"control": "torque"}, ["control", "primitive", "joint"]),
        ({"friction": -0.1}, ["friction", "0", "5"]),
        ({"friction": float("nan")}, ["friction"]),
        ({"num_objects": 50}, ["num_objects", "1"]),
        ({"num_objects": 0}, ["num_objects", "1"]),
        ({"mass_range": (0.0, 0.5)}, ["mass_range", "0 <"]),
        ({"mass_range": (-0.2, 0.5)}, ["mass_range", "0"]),
        ({"mass_range": (0.5, 0.2)}, ["mass_range", "0.5"]),
        ({"sensor_noise": -1.0}, ["sensor_noise", "0"]),
        ({"integrator": "rk4"}, ["integrator", "implicitfast", "implicit"]),
        ({"contact_debounce": 0}, ["contact_debounce", "1..5"]),
        ({"contact_debounce": 1.5}, ["contact_debounce", "integer"]),
    ],
    ids=["control", "friction", "friction-nan", "too-many", "zero-objects", "zero-mass",
         "negative-mass", "mass-order", "noise", "integrator", "debounce", "debounce-float"],
)
def test_bad_kwargs_raise_value_error(task_id, kwargs, words):
    with pytest.raises(ValueError) as info:
        gym.make(task_id, **{**FAST, **kwargs})
    message = str(info.value)
    for word in words:
        assert word in message, (message, word)


BIG = tuple(PrimitiveAsset(f"drum{i}", "cylinder", (0.1, 0.05)) for i in range(6))


def test_more_objects_than_fit_in_the_bin():
    LocalizeEnv(object_set=BIG, num_objects=1)  # one fits
    with pytest.raises(ValueError) as info:
        LocalizeEnv(object_set=BIG, num_objects=4)
    assert "num_objects=4" in str(info.value) and "fewer" in str(info.value)


def test_more_objects_than_in_the_pool():
    with pytest.raises(ValueError, match="num_objects=6"):
        LocalizeEnv(object_set="primitives", num_objects=6)


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
@pytest.mark.parametrize("control", ["primitive", "joint"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_raise(task_id, control, bad):
    env = gym.make(task_id, control=control, **FAST).unwrapped
    env.reset(seed=0)
    if control == "joint":
        action = np.zeros(env.action_space.shape, np.float32)
        action[1] = bad
    else:
        action = np.float64(bad)
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step(action)
    env.close()


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
def test_out_of_space_box_actions_are_clipped(task_id):
    a = gym.make(task_id, control="joint", **FAST).unwrapped
    b = gym.make(task_id, control="joint", **FAST).unwrapped
    a.reset(seed=2)
    b.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-1, 1, a.action_space.shape).astype(np.float32)
        big = action * 7.0
        big[np.abs(action) < 0.2] = action[np.abs(action) < 0.2]
        clipped = np.clip(big, -1, 1)
        oa = a.step(big)[0]
        ob = b.step(clipped)[0]
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k], err_msg=k)
    a.close()
    b.close()


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
def test_step_before_reset_raises(task_id):
    env = gym.make(task_id, **FAST)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    raw = gym.make(task_id, **FAST).unwrapped
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        raw.step(0)


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
@pytest.mark.parametrize("control", ["primitive", "joint"])
@pytest.mark.parametrize("blowup", ["huge_qvel", "nan_qpos", "absurd_ctrl"])
def test_physics_blowup_truncates(task_id, control, blowup):
    env = gym.make(task_id, control=control, **FAST).unwrapped
    env.reset(seed=0)
    if blowup == "huge_qvel":
        env.data.qvel[:] = 1e12
    elif blowup == "nan_qpos":
        env.data.qpos[0] = np.nan
    else:
        env.model.actuator_gainprm[:, 0] *= 1e9
        env.model.actuator_biasprm[:, 1] *= 1e9
        env.data.qvel[:] = 1e3
    action = env.action_space.sample() if control == "joint" else 0
    obs, reward, terminated, truncated, info = env.step(action)
    assert truncated and not terminated
    assert "physics_error" in info and info["physics_error"]
    assert np.isfinite(reward)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(action)
    env.close()


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
def test_a_retired_version_names_the_current_id(task_id):
    # -v0 is the world before the changes each task's Version History lists since it: not
    # registered, so Gymnasium refuses it with DeprecatedEnv, naming the -v1 id
    assert task_id.endswith("-v1") and task_id in gym.registry
    old = task_id.replace("-v1", "-v0")
    assert old not in gym.registry
    with pytest.warns(DeprecationWarning), \
            pytest.raises(gym.error.DeprecatedEnv, match=f"Please use `{task_id}` instead"):
        gym.make(old)


def test_task_names_and_ids_across_versions():
    from tactofind_envs.registration import task_id, task_name

    assert task_id("Localize") == task_id("Localize-v0") == "TactoFind/Localize-v1"
    assert task_name("TactoFind/Identify-v0") == task_name("Identify-v1") == "Identify"
    with pytest.raises(ValueError, match="Sort-v0.*Localize, Identify, Grasp, Retrieve"):
        task_name("TactoFind/Sort-v0")
