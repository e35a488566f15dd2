"""MuJoCo integrators, in one run: what ``integrator="implicit"`` costs and what it fixes.

    python benchmarks/integrators.py [--blocks 5] [--out benchmarks/results/integrators.md]

1. Speed: raw ``mj_step`` rate of a task's compiled scene under each integrator, from the same
   state (after a seeded reset), blocks interleaved and medians reported, so a busy CPU hits
   both alike. Scenes: Localize-v1 under ``paper`` (3 objects) and Retrieve-v1 under ``hard``
   (6 light objects).
2. Stability: resets of Retrieve-v1 under ``hard`` on the seeds whose full-retrieval (Table IV)
   scenes diverged under implicitfast (``benchmarks/results/retrieval.md``, 11 of 200 at 5686fdc), under each
   integrator: how many raise ``PhysicsError``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import tactofind_envs  # noqa: F401
from tactofind.bench.provenance import RESULTS as RESULTS_DIR
from tactofind.bench.provenance import provenance
from tactofind_envs.atomic import atomic_write
from tactofind_envs.world.bin_scene import INTEGRATORS
from tactofind_envs.world.controllers import PhysicsError

RESULTS = RESULTS_DIR / "integrators.md"
SCENES = (("TactoFind/Localize-v1", "paper", {}), ("TactoFind/Retrieve-v1", "hard",
                                                  {"object_split": "val"}))
# Full-retrieval table seeds of the hard row that raised PhysicsError under implicitfast (at 5686fdc).
# Found by resetting every seed of that table (1,000,000..199) under implicitfast with every body
# awake, after scenes kept their drawn object order (before it, other seeds: 1,000,018, ...);
# of the five found, 1,000,067 no longer diverges with island sleeping, the default since,
# and 1,000,002 and 1,000,163 no longer since readings at the camera rate (fc4c9f7: the
# reset's reference taps of the target run at other speeds). integrators.md, measured at
# 46ce2b6, has all four.
DIVERGED_SEEDS = (1_000_012, 1_000_170)
STEPS_PER_BLOCK = 2000


def step_rates(task: str, scenario: str, kwargs: dict, blocks: int) -> dict[str, float]:
    """Median raw mj_step rate (steps/s) per integrator, every block from the same state."""
    env = gym.make(task, scenario=scenario, **kwargs).unwrapped
    env.reset(seed=0)
    model, start = env.world.model, env.world.data
    times: dict[str, list[float]] = {name: [] for name in INTEGRATORS}
    for _ in range(blocks):
        for name, integrator in INTEGRATORS.items():
            model.opt.integrator = integrator
            data = mujoco.MjData(model)
            data.qpos[:], data.qvel[:], data.ctrl[:] = start.qpos, start.qvel, start.ctrl
            tic = time.perf_counter()
            mujoco.mj_step(model, data, nstep=STEPS_PER_BLOCK)
            times[name].append(time.perf_counter() - tic)
    env.close()
    return {name: STEPS_PER_BLOCK / float(np.median(t)) for name, t in times.items()}


def diverged(integrator: str) -> list[int]:
    """The DIVERGED_SEEDS whose hard-scenario Retrieve-v1 reset raises PhysicsError."""
    env = gym.make("TactoFind/Retrieve-v1", scenario="hard", object_split="val",
                   integrator=integrator)
    failed = []
    for seed in DIVERGED_SEEDS:
        try:
            env.reset(seed=seed)
        except PhysicsError:
            failed.append(seed)
    env.close()
    return failed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=5)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    start = time.perf_counter()
    lines = ["# MuJoCo integrators: speed and stability", "",
             "## 1. Raw `mj_step` rate from the same state (steps/s, one core)", "",
             "| scene | " + " | ".join(INTEGRATORS) + " | implicit / implicitfast |",
             "|---|" + "---|" * (len(INTEGRATORS) + 1)]
    for task, scenario, kwargs in SCENES:
        rates = step_rates(task, scenario, kwargs, args.blocks)
        ratio = rates["implicit"] / rates["implicitfast"]
        lines.append(f"| {task}, {scenario} | " + " | ".join(f"{r:,.0f}" for r in rates.values())
                     + f" | {ratio:.2f} |")
    lines += ["", f"Medians of {args.blocks} interleaved blocks of {STEPS_PER_BLOCK} steps, each "
              "from the state after `reset(seed=0)`.", "",
              "## 2. Hard-scenario resets that diverge", "",
              f"Retrieve-v1, `scenario=\"hard\"`, `val` objects, on the {len(DIVERGED_SEEDS)} "
              "full-retrieval table seeds whose scenes raised `PhysicsError` under implicitfast: "
              + ", ".join(f"{s:,}" for s in DIVERGED_SEEDS) + ".", "",
              "| integrator | resets raising PhysicsError |", "|---|---|"]
    for name in INTEGRATORS:
        failed = diverged(name)
        lines.append(f"| {name} | {len(failed)} of {len(DIVERGED_SEEDS)}"
                     + (f" ({', '.join(f'{s:,}' for s in failed)})" if failed else "") + " |")
    lines += ["", *provenance(", ".join(str(s) for s in DIVERGED_SEEDS) + " (stability); 0 (speed)",
                              time.perf_counter() - start, "1 process")]
    atomic_write(args.out, "\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
