"""Env steps per second of every task in both control modes, on one core.

Random actions (primitive: uniform over the valid macro actions of ``action_masks()``; joint:
uniform in the Box) on the mesh set's ``train`` split, seeded; resets are included in the
wall time, their settling physics is not counted as simulated time. Reports env steps/s,
simulated seconds per wall second and physics substeps/s (simulated time / timestep).

    python benchmarks/task_speed.py [--steps 300] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tactofind_envs
from tactofind.bench.provenance import provenance
from tactofind_envs.atomic import atomic_write

RESULTS = Path(__file__).resolve().parent / "results" / "task_speed.md"


def measure(task_id: str, control: str, steps: int, seed: int = 0) -> tuple[float, float, float]:
    env = gym.make(task_id, control=control)
    base = env.unwrapped
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    sim, start = 0.0, time.perf_counter()
    t0 = base.data.time
    for _ in range(steps):
        if control == "primitive":
            action = int(rng.choice(np.flatnonzero(base.action_masks())))
        else:
            action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            sim += base.data.time - t0
            env.reset()
            t0 = base.data.time
    sim += base.data.time - t0
    wall = time.perf_counter() - start
    substeps = sim / base.model.opt.timestep
    env.close()
    return steps / wall, sim / wall, substeps / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args()
    start = time.perf_counter()
    load0 = os.getloadavg()[0]
    lines = ["# Env steps per second, one core, random actions, mesh `train` set", "",
             f"Load average at start {load0:.1f} on {os.cpu_count()} cores (the cores may be shared "
             "with other jobs: the rates are lower bounds).", "",
             "| task | control | env steps/s | simulated s per wall s | physics substeps/s |",
             "|---|---|---|---|---|"]
    for task_id in tactofind_envs.TASK_IDS:
        for control in ("primitive", "joint"):
            rate, sim, sub = measure(task_id, control, args.steps)
            lines.append(f"| {task_id} | {control} | {rate:.1f} | {sim:.1f} | {sub:.0f} |")
            print(lines[-1], flush=True)
    lines += ["", "A primitive step is one whole macro action (a probe, a tap, a grasp with its "
              "lift and hold), a joint step one control period. Resets (a compile when the object "
              "set is new, settling, a task's target presentation) count in the wall time.", "",
              f"Load average at end: {os.getloadavg()[0]:.1f}.", "",
              *provenance(f"0 (actions from numpy default_rng(0)), {args.steps} steps per row",
                          time.perf_counter() - start, "1 (the main process)")]
    atomic_write(Path(args.out), "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
