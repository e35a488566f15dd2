"""The animation at the top of each task's page: a scripted episode, rendered (committed GIFs).

    MUJOCO_GL=egl python docs/task_images.py            # every registered task
    MUJOCO_GL=egl python docs/task_images.py Grasp      # the ids that contain "Grasp"

For each task: the first seed (from 0) whose scripted episode succeeds, run once to learn its
length in simulated time, then again with a substep observer (as
``tactofind_envs.video.SubstepVideo`` records) keeping ``FRAMES`` frames evenly spaced in
simulated time. Writes ``docs/images/tasks/<task>.gif`` (``<task>`` the id's name in lower
case, without its version) and prints the seed and size of each.
"""

from __future__ import annotations

import io
import sys

import gymnasium as gym
import numpy as np
from PIL import Image

import tactofind_envs
from generate_pages import IMAGES_DIR as IMAGES
from generate_pages import image_name
from tactofind_envs.atomic import atomic_write
from tactofind_policies import scripted_policy

FRAMES, SIZE, FRAME_MS, LAST_FRAME_MS = 32, 200, 160, 1500
SEEDS = range(6)


def _episode(env, seed: int, on_time=None) -> tuple[float, bool]:
    """The scripted episode; ``on_time(t)`` after every substep; (simulated s, success)."""
    base = env.unwrapped
    base.substep_callback = None if on_time is None else lambda: on_time(base.data.time)
    policy = scripted_policy(env)
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            return base.data.time, bool(info["is_success"])


def frames(task_id: str) -> tuple[int, list[np.ndarray]]:
    """(seed, frames) of the first successful scripted episode."""
    env = gym.make(task_id, render_mode="rgb_array", width=SIZE, height=SIZE)
    for seed in SEEDS:
        length, success = _episode(env, seed)
        if success:
            break
    shots = [length * i / (FRAMES - 1) for i in range(FRAMES)]
    kept = []

    def on_time(t: float) -> None:
        if shots and t >= shots[0]:
            kept.append(env.render())
            while shots and t >= shots[0]:
                shots.pop(0)

    _episode(env, seed, on_time)
    kept.append(env.render())  # the end
    env.close()
    return seed, kept


def gif(images: list[np.ndarray]) -> bytes:
    """An optimised GIF, every frame on one adaptive palette; the last frame held."""
    first = Image.fromarray(images[0]).quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    pictures = [Image.fromarray(a).quantize(palette=first, dither=Image.Dither.NONE)
                for a in images]
    out = io.BytesIO()
    durations = [FRAME_MS] * (len(pictures) - 1) + [LAST_FRAME_MS]
    pictures[0].save(out, format="GIF", save_all=True, append_images=pictures[1:],
                     duration=durations, loop=0, optimize=True)
    return out.getvalue()


def main(patterns: list[str]) -> None:
    IMAGES.mkdir(parents=True, exist_ok=True)
    for task_id in tactofind_envs.TASK_IDS:
        if patterns and not any(p in task_id for p in patterns):
            continue
        seed, images = frames(task_id)
        data = gif(images)
        atomic_write(IMAGES / image_name(task_id), data)
        print(f"{task_id}: seed {seed}, {len(images)} frames, {len(data) / 1000:.0f} kB")


if __name__ == "__main__":
    main(sys.argv[1:])
