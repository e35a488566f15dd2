"""Physical claims about the object set: every object rests in each of its stable poses.

Dropped 3 mm above its resting height on a 0.40 x 0.40 m table (the bin's inner size), an object
must land, stop and stay where it was put. The default run checks one object per family and
split; ``-m slow`` checks every pose of every object.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from tactofind_envs.objects import SPLITS, load_object_set
from tactofind_envs.objects.builder.settle import place_in_grid, settle, table_scene

EVERY = [a for s in SPLITS for a in load_object_set(split=s)]


def _sample():
    seen, out = set(), []
    for a in EVERY:
        if (a.family, a.split) not in seen:
            seen.add((a.family, a.split))
            out.append(a)
    return out


def _check_rests(asset):
    spec = asset.build_spec
    for pose in asset.stable_poses:
        result = settle(spec(), pose.quat, pose.z, duration=2.0)
        assert result.on_table, f"{asset.name} rolled off the table from pose {pose}"
        assert result.rests(), f"{asset.name} did not come to rest in pose {pose}: {result}"
        assert abs(result.final_z - pose.z) < 0.004, (asset.name, result.final_z, pose.z)


@pytest.mark.parametrize("asset", _sample(), ids=lambda a: a.name)
def test_sample_rests_in_every_stable_pose(asset):
    _check_rests(asset)


@pytest.mark.slow
@pytest.mark.parametrize("asset", EVERY, ids=lambda a: a.name)
def test_every_object_rests_in_every_stable_pose(asset):
    _check_rests(asset)


def test_five_object_scene_steps_without_warnings():
    heavy = sorted(EVERY, key=lambda a: -a.num_parts)[:5]
    model = table_scene([a.build_spec() for a in heavy], table_half=0.4).compile()
    data = mujoco.MjData(model)
    poses = [(a.stable_poses[0].quat, a.stable_poses[0].z) for a in heavy]
    spacing = 2 * max(a.stable_poses[0].radius_xy for a in heavy) + 0.01
    place_in_grid(model, data, poses, spacing=spacing)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mujoco.mj_step(model, data, nstep=800)
    assert all(w.number == 0 for w in data.warning)
    assert np.all(np.isfinite(data.qpos))
    assert np.linalg.norm(data.qvel) < 0.05
