"""A video of every episode, frames inside the macro actions included (the ``[video]`` extra).

Gymnasium's ``RecordVideo`` records one frame per env step: in joint control that is the whole
motion (``render_fps`` is the control rate, 1 / ``dt`` = 20 Hz), but a primitive step is a macro
action seconds long, so it gets one frame per probe or tap (its ``render_fps`` is 2: two macro
actions a second). :class:`SubstepVideo` records what happens inside them: the world calls
``substep_callback`` after every physics substep of a macro action, and the wrapper keeps a
frame every ``speedup / fps`` simulated seconds. A substep observer turns off the world's
free-air fast-forward (every substep is stepped), so recorded episodes run slower.

    env = SubstepVideo(gym.make("TactoFind/Localize-v1", render_mode="rgb_array"), "videos")
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import gymnasium as gym

from tactofind_envs.extras import import_extra

#: default speed of the video against simulated time, per control mode
SPEEDUP = {"primitive": 8.0, "joint": 1.0}


class SubstepVideo(gym.Wrapper):
    """Writes ``{video_folder}/{name_prefix}-episode-{n}.mp4`` for every episode that
    ``episode_trigger(n)`` selects (all by default), as RecordVideo names them.

    ``fps`` frames a second of video, each ``speedup / fps`` simulated seconds apart (default
    ``speedup``: 8 in primitive control, 1 in joint control). Frames stream to the file; a file
    is complete (renamed from a ``.part.mp4``) when its episode ends or the env closes.
    """

    def __init__(self, env: gym.Env, video_folder: str | Path, name_prefix: str = "tactofind",
                 episode_trigger: Callable[[int], bool] | None = None, fps: int = 25,
                 speedup: float | None = None):
        super().__init__(env)
        if env.render_mode != "rgb_array":
            raise ValueError(f"SubstepVideo needs render_mode='rgb_array', got {env.render_mode!r}")
        self.video_folder = Path(video_folder)
        self.name_prefix = name_prefix
        self.episode_trigger = episode_trigger or (lambda episode: True)
        self.fps = int(fps)
        base = env.unwrapped
        self.frame_seconds = (speedup or SPEEDUP[base.control]) / self.fps
        self.episode = -1
        self.last_path: Path | None = None  # the latest finished video
        self._writer = None
        self._path: Path | None = None
        self._next_frame = 0.0
        self._chained = base.substep_callback
        base.substep_callback = self._on_substep  # read by the world at every reset

    def _on_substep(self) -> None:
        if self._chained is not None:
            self._chained()
        self._capture()

    def _capture(self, force: bool = False) -> None:
        if self._writer is None:
            return
        now = self.env.unwrapped.data.time
        if force or now >= self._next_frame:
            self._writer.append_data(self.env.render())
            self._next_frame = max(self._next_frame + self.frame_seconds, now)

    def reset(self, **kwargs):
        self._finish()
        self.episode += 1
        if self.episode_trigger(self.episode):
            imageio = import_extra("imageio.v2", "video")
            self.video_folder.mkdir(parents=True, exist_ok=True)
            self._path = self.video_folder / f"{self.name_prefix}-episode-{self.episode}.mp4"
            self._writer = imageio.get_writer(self._path.with_suffix(".part.mp4"), fps=self.fps,
                                              macro_block_size=8)
            self._next_frame = 0.0
        obs, info = self.env.reset(**kwargs)
        self._capture(force=True)  # the scene as the episode starts
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._capture()  # joint steps have no substep observer; a macro action's end
        if terminated or truncated:
            self._finish()
        return obs, reward, terminated, truncated, info

    def _finish(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            self._path.with_suffix(".part.mp4").replace(self._path)
            self.last_path = self._path

    def close(self):
        self._finish()
        super().close()
