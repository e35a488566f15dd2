"""Videos: render_fps per control mode, Gymnasium's RecordVideo (the [video] extra's moviepy)
and SubstepVideo, which records the frames inside macro actions."""

from __future__ import annotations

import gymnasium as gym
import imageio.v2 as imageio
import pytest

from tactofind_envs import TASK_IDS
from tactofind_envs.video import SubstepVideo

LOCALIZE = next(task_id for task_id in TASK_IDS if "/Localize-" in task_id)
SMALL = {"num_objects": 1, "width": 96, "height": 96, "render_mode": "rgb_array"}


def _frames(path) -> int:
    return imageio.get_reader(path).count_frames()


def test_render_fps_is_the_rate_of_one_frame_per_step():
    joint = gym.make(LOCALIZE, control="joint")
    assert joint.metadata["render_fps"] == round(1 / joint.unwrapped.dt) == 20
    primitive = gym.make(LOCALIZE)
    assert primitive.metadata["render_fps"] == 2
    joint.close(), primitive.close()


def test_record_video_writes_a_frame_per_step(tmp_path):
    env = gym.wrappers.RecordVideo(gym.make(LOCALIZE, control="joint", **SMALL),
                                   str(tmp_path / "videos"))
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    # the reset's frame and one per step (moviepy's encoder may repeat the last one)
    assert _frames(video) in (6, 7)


@pytest.mark.parametrize("control", ["primitive", "joint"])
def test_substep_video_records_inside_macro_actions(tmp_path, control):
    env = SubstepVideo(gym.make(LOCALIZE, control=control, **SMALL), tmp_path, fps=10)
    env.reset(seed=0)
    for _ in range(2):
        env.step(0 if control == "primitive" else env.action_space.sample())
    simulated = env.unwrapped.data.time
    env.close()
    path = tmp_path / "tactofind-episode-0.mp4"
    assert env.last_path == path and not list(tmp_path.glob("*.part.mp4"))
    # a frame every speedup / fps simulated seconds, from the reset on (two steps, many frames)
    expected = simulated * 10 / (8.0 if control == "primitive" else 1.0)
    assert abs(_frames(path) - expected) <= 2, (_frames(path), expected)
    assert _frames(path) > 3


def test_substep_video_needs_rgb_array():
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        SubstepVideo(gym.make(LOCALIZE), "unused")
