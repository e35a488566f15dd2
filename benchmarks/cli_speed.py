"""Wall time of each `tactofind` subcommand's --help and of a tiny run, two trees in one run.

    python benchmarks/cli_speed.py --before /tmp/wt_before [--rounds 3]

Each command runs as ``python -m tactofind.cli ...`` in a fresh process with the tree on
PYTHONPATH (``--before``: e.g. a git worktree of an older commit; the after tree is this
checkout), from a scratch folder; the trees alternate, and each figure is the median of
``--rounds`` (--help, --version) or one run (the tiny runs). A command a tree lacks (or that fails there) shows its exit status. Writes
benchmarks/results/cli_speed.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tactofind.bench.provenance import RESULTS, provenance
from tactofind_envs.atomic import atomic_write

AFTER = Path(__file__).resolve().parents[1]
TINY_RL = ["--task", "Localize-v1", "--steps", "64", "--seeds", "1", "--eval-episodes", "1",
           "--n-envs", "1", "--vec-env", "dummy", "--fidelity", "kinematic", "--eval-fidelity",
           "kinematic", "--num-objects", "1", "--curve-points", "0", "--log-dir", ""]
COMMANDS = [
    ("--help", ["--help"]), ("--version", ["--version"]),
    ("retrieve --help", ["retrieve", "--help"]), ("objects --help", ["objects", "--help"]),
    ("encoder --help", ["encoder", "--help"]),
    ("encoder train --help", ["encoder", "train", "--help"]), ("bench --help", ["bench", "--help"]),
    ("bench tables --help", ["bench", "tables", "--help"]),
    ("bench rl --help", ["bench", "rl", "--help"]), ("record --help", ["record", "--help"]),
    ("objects show (val, 48 px tiles)", ["objects", "show", "--split", "val", "--out", "s.png",
                                         "--size", "48"]),
    ("bench rl (64 steps, 1 seed, 1 episode, twin)", ["bench", "rl", *TINY_RL]),
    ("record (1 random episode, twin)", ["record", "--policy", "random", "--episodes", "1",
                                         "--reference-episodes", "1", "--env-kwarg",
                                         "num_objects=1", "--env-kwarg", "fidelity=kinematic",
                                         "--out", "ds"]),
    ("retrieve (1 object)", ["retrieve", "--num-objects", "1"]),
]


def timed(tree: Path, argv: list[str]) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": "egl"}
    with tempfile.TemporaryDirectory() as scratch:
        start = time.perf_counter()
        run = subprocess.run([sys.executable, "-m", "tactofind.cli", *argv], cwd=scratch, env=env,
                             capture_output=True, timeout=900)
        return time.perf_counter() - start, run.returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True, help="the older tree")
    parser.add_argument("--rounds", type=int, default=3, help="runs per command and tree")
    args = parser.parse_args()
    start = time.perf_counter()
    load = os.getloadavg()
    rows = []
    for name, argv in COMMANDS:
        times = {"before": [], "after": []}
        codes = {}
        for _ in range(args.rounds if name.endswith("--help") or name == "--version" else 1):
            for label, tree in (("before", args.before), ("after", AFTER)):
                seconds, codes[label] = timed(tree, argv)
                times[label].append(seconds)
        cells = [f"{statistics.median(times[k]):.2f} s" if codes[k] == 0 else f"exit {codes[k]}"
                 for k in ("before", "after")]
        rows.append(f"| `tactofind {name}` | {cells[0]} | {cells[1]} |")
        print(rows[-1], flush=True)
    lines = ["# Command line: wall time", "",
             f"`--help` and `--version`: median of {args.rounds} runs per tree; tiny runs: one run "
             "per tree. Trees alternate; each run is a fresh `python -m tactofind.cli` process "
             f"from a scratch folder (imports included). Before: `{args.before}`; after: this "
             f"checkout. Load average when it started: {load[0]:.2f} (1 min), {load[1]:.2f} "
             "(5 min), other processes included.", "",
             "| command | before | after |", "|---|---|---|", *rows, "",
             *provenance("reset seed 0 (tiny runs)", time.perf_counter() - start, "1 process")]
    atomic_write(RESULTS / "cli_speed.md", "\n".join(lines) + "\n")
    print(f"wrote {RESULTS / 'cli_speed.md'}")


if __name__ == "__main__":
    main()
