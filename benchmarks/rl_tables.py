"""Learned vs scripted tables: the `tactofind bench rl` runs published in benchmarks/results/.

Runs one after another (each uses two SubprocVecEnv workers), smallest first, with the budgets
below (sized to about 35 minutes on a shared 2-core machine; see benchmarks/results/speed.md):

    python benchmarks/rl_tables.py [--only grasp_primitive ...] [--backend ray --address auto]

Flags after the script's own (``--backend``, ``--address``, ``--workers``) go to every
`tactofind bench rl` call: with Ray, each run's training seeds are Ray tasks.
"""

from __future__ import annotations

import argparse
import time

from tactofind.cli import main as tactofind

COMMON = ["--seeds", "3", "--n-envs", "2", "--object-set", "primitives", "--no-progress",
          "--publish"]
RUNS = {
    "grasp_primitive": ["--task", "Grasp-v1", "--algo", "ppo", "--control", "primitive",
                        "--steps", "1024", "--eval-episodes", "20", "--curve-points", "4",
                        "--curve-episodes", "10"],
    "grasp_primitive_masked": ["--task", "Grasp-v1", "--algo", "maskable_ppo", "--control",
                               "primitive", "--steps", "1024", "--eval-episodes", "20",
                               "--curve-points", "4", "--curve-episodes", "10"],
    "grasp_joint_ppo": ["--task", "Grasp-v1", "--algo", "ppo", "--control", "joint",
                        "--steps", "30000", "--eval-episodes", "10", "--curve-points", "5",
                        "--curve-episodes", "4"],
    "grasp_joint_sac": ["--task", "Grasp-v1", "--algo", "sac", "--control", "joint",
                        "--steps", "10000", "--eval-episodes", "10", "--curve-points", "4",
                        "--curve-episodes", "4"],
    "localize_primitive": ["--task", "Localize-v1", "--algo", "maskable_ppo", "--control",
                           "primitive", "--steps", "3072", "--eval-episodes", "10",
                           "--curve-points", "3", "--curve-episodes", "4"],
    "identify_primitive": ["--task", "Identify-v1", "--algo", "maskable_ppo", "--control",
                           "primitive", "--steps", "2048", "--eval-episodes", "10",
                           "--curve-points", "3", "--curve-episodes", "4"],
    # Capped episodes: an untrained deterministic policy can loop on taps up to the registered
    # 1250 steps (Identify-v1's seeds 1 and 2 ran into its 650); scripted needs ~150 here.
    "retrieve_primitive": ["--task", "Retrieve-v1", "--algo", "maskable_ppo", "--control",
                           "primitive", "--steps", "1536", "--eval-episodes", "4",
                           "--curve-points", "1", "--curve-episodes", "2",
                           "--max-episode-steps", "250"],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = [r for r in RUNS if r != "grasp_primitive_masked"]  # masks are all-true in Grasp
    parser.add_argument("--only", nargs="*", default=default, choices=list(RUNS))
    args, extra = parser.parse_known_args()
    for name in args.only:
        start = time.perf_counter()
        flags = RUNS[name] + COMMON + extra
        print(f"== {name}: tactofind bench rl {' '.join(flags)}", flush=True)
        code = tactofind(["bench", "rl", *flags])
        print(f"== {name}: exit {code}, {time.perf_counter() - start:.0f} s", flush=True)


if __name__ == "__main__":
    main()
