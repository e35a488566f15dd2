"""Joint-control steps counted in instructions, not seconds: a speed comparison a shared VM's
noise cannot move.

On the 2-core VM the project is developed on, the wall time of the same joint-control run
varies by 15-20 % between processes, even with two trees running side by side, so
``physics_speed.py``'s joint row cannot tell a few per cent apart. Valgrind's callgrind counts
the instructions a run executes, which load does not change. Per code tree (git worktrees, as
``physics_speed.py`` takes them) this runs Localize joint control with seeded random actions
(development seed 100) for 0 and for ``--steps`` steps, ``--repeats`` times each under
``PYTHONHASHSEED=0``; the per-step figure is the difference over the steps (start-up and reset
cancel). Writes ``benchmarks/results/joint_step_instructions.md``.

    git worktree add /tmp/wt_49cf61b 49cf61b
    python benchmarks/joint_step_instructions.py --tree 49cf61b=/tmp/wt_49cf61b --tree HEAD=.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "joint_step_instructions.md"
EPISODE = """
import sys
import gymnasium as gym
import numpy as np
import tactofind_envs
ids = [i for i in ("TactoFind/Localize-v1", "TactoFind/Localize-v0") if i in gym.registry]
env = gym.make(ids[0], control="joint")
env.reset(seed=100)
rng = np.random.default_rng(100)
for action in rng.uniform(-1, 1, (int(sys.argv[1]), *env.action_space.shape)).astype(np.float32):
    *_, terminated, truncated, _ = env.step(action)
    if terminated or truncated:
        break
"""


def instructions(tree: Path, steps: int, script: Path) -> int:
    """Instructions callgrind counts for the episode script run in ``tree`` with ``steps``."""
    with tempfile.TemporaryDirectory() as scratch:
        env = {**os.environ, "PYTHONPATH": str(tree), "PYTHONHASHSEED": "0",
               "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        done = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={scratch}/out",
             sys.executable, str(script), str(steps)],
            env=env, capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", done.stderr).group(1))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="NAME=PATH",
                        help="a code tree to count (the first is the baseline)")
    parser.add_argument("--steps", type=int, default=400, help="joint steps counted")
    parser.add_argument("--repeats", type=int, default=2, help="runs per tree and step count")
    args = parser.parse_args(argv)
    trees = [(name, Path(path).resolve()) for name, _, path in
             (item.partition("=") for item in args.tree)]
    start = time.perf_counter()
    per_step = {}
    with tempfile.TemporaryDirectory() as scratch:
        script = Path(scratch) / "episode.py"
        script.write_text(EPISODE)
        for name, tree in trees:
            empty = [instructions(tree, 0, script) for _ in range(args.repeats)]
            full = [instructions(tree, args.steps, script) for _ in range(args.repeats)]
            per_step[name] = ((statistics.mean(full) - statistics.mean(empty)) / args.steps,
                              empty, full)
    from tactofind.bench.provenance import provenance

    base = trees[0][0]
    lines = ["# Joint-control steps in instructions", "",
             f"Localize joint control, seeded random actions (development seed 100), {args.steps} "
             f"steps; per tree {args.repeats} runs of 0 steps and {args.repeats} of {args.steps}, "
             "counted by valgrind's callgrind (`PYTHONHASHSEED=0`). Per step: the difference of "
             "the means over the steps, so start-up and the reset cancel. Load does not change "
             "these counts, as it changes this VM's wall times by 15-20 %.", "",
             f"| tree | instructions per step | against `{base}` | runs of 0 steps | "
             f"runs of {args.steps} steps |", "|---|---|---|---|---|"]
    for name, _ in trees:
        step, empty, full = per_step[name]
        lines.append(f"| `{name}` | {step:,.0f} | {step / per_step[base][0]:.4f}x | "
                     f"{', '.join(f'{n:,}' for n in empty)} | {', '.join(f'{n:,}' for n in full)} |")
    lines += ["", *provenance("100", time.perf_counter() - start, "1 process, in turn"),
              "- trees: " + "; ".join(f"`{n}` = {p}" for n, p in trees)]
    RESULTS.write_text("\n".join(lines) + "\n")
    print(RESULTS.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
