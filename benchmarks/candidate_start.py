"""Where identification and grasping start, and what it changes: candidate_start paired.

Runs the scripted policy (the paper's method) on Identify-v1 and Grasp-v1 on the same
development scenes once per value of the world setting ``candidate_start``: ``noise`` (the
isotropic Gaussian start of ``-v0``, mean distance 1.6 cm) and ``localization`` (the default:
error vectors drawn from the scripted localization's measured errors, outliers included).
Writes ``benchmarks/results/candidate_start.md``: success per value with 95 % Wilson
intervals, the paired difference, and the mean distance of the starting centers from the truth.

    python benchmarks/candidate_start.py --scenes 100 --workers 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from tactofind_envs.seeds import EVAL_SEED_START

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "candidate_start.md"
RECORDS = ROOT / "benchmarks" / "results" / "candidate_start.jsonl"
TASKS = ("Identify", "Grasp")
VALUES = ("noise", "localization")
SEED_START = 310_000  # development seeds (below 1,000,000)


def episode(task: str, value: str, seed: int) -> dict:
    """One scripted episode: its success and how far its starting centers were off."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_policies import scripted_policy

    env = gym.make(f"TactoFind/{task}-v1", candidate_start=value)
    policy = scripted_policy(env, "tactofind")
    start = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    truth = env.unwrapped.world.initial_object_positions[:, :2]
    if task == "Identify":
        starts = np.asarray(obs["candidate_centers"], float).reshape(-1, 2)
    else:
        starts = env.unwrapped.check.center[None, :2]
    offsets = np.linalg.norm(starts - truth[:len(starts)], axis=1)
    if hasattr(policy, "reset"):
        policy.reset()
    steps, done = 0, False
    while not done:  # tactofind_policies.base.run_episode's loop, from the reset above
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        steps, done = steps + 1, terminated or truncated
    env.close()
    return {"task": task, "value": value, "seed": seed, "is_success": bool(info["is_success"]),
            "start_error": float(offsets.mean()), "steps": steps,
            "wall": time.perf_counter() - start}


def summary(records: list[dict], wall: float, workers: int) -> list[str]:
    from tactofind.bench.provenance import provenance
    from tactofind.bench.stats import wilson

    lines = ["# Where identification and grasping start: `candidate_start`", "",
             "Scripted policy on the same development scenes per value: `noise` is the start of "
             "`-v0` (true centers plus isotropic Gaussian noise of mean distance 1.6 cm), "
             "`localization` the default of `-v1` (true centers plus error vectors drawn from "
             "the scripted localization's measured errors, outliers included: "
             "[localization_errors.md](localization_errors.md)). Success with 95 % Wilson "
             "intervals; the paired difference with its standard error.", "",
             "| task | scenes | success, noise | success, localization | paired difference | "
             "start error, noise (cm) | start error, localization (cm) |",
             "|---|---|---|---|---|---|---|"]
    for task in TASKS:
        by = {v: {r["seed"]: r for r in records if r["task"] == task and r["value"] == v}
              for v in VALUES}
        seeds = sorted(set(by[VALUES[0]]) & set(by[VALUES[1]]))
        if not seeds:
            continue
        cells = []
        for value in VALUES:
            wins = sum(by[value][s]["is_success"] for s in seeds)
            low, high = wilson(wins, len(seeds))
            cells.append(f"{100 * wins / len(seeds):.1f} % [{100 * low:.1f}, {100 * high:.1f}]")
        diff = np.array([float(by[VALUES[1]][s]["is_success"]) - by[VALUES[0]][s]["is_success"]
                         for s in seeds])
        se = diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else 0.0
        errors = [np.mean([by[v][s]["start_error"] for s in seeds]) * 100 for v in VALUES]
        lines.append(f"| {task}-v1 | {len(seeds)} | {cells[0]} | {cells[1]} | "
                     f"{100 * diff.mean():+.1f} ± {100 * se:.1f} points | {errors[0]:.2f} | "
                     f"{errors[1]:.2f} |")
    seeds = sorted({r["seed"] for r in records})
    return lines + [""] + provenance(f"{seeds[0]}..{seeds[-1]} (development)", wall,
                                     f"{workers} process{'es' if workers > 1 else ''}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=100, help="scenes per task and value")
    parser.add_argument("--seed-start", type=int, default=SEED_START,
                        help="first development seed (below 1,000,000)")
    parser.add_argument("--workers", type=int, default=1, help="processes")
    args = parser.parse_args(argv)
    if args.seed_start + args.scenes > EVAL_SEED_START:
        parser.error("--seed-start: the seeds must stay below 1,000,000")
    done = {}
    if RECORDS.exists():  # a stopped run resumes
        for line in RECORDS.read_text().splitlines():
            record = json.loads(line)
            done[(record["task"], record["value"], record["seed"])] = record
    units = [(t, v, s) for t in TASKS for v in VALUES
             for s in range(args.seed_start, args.seed_start + args.scenes)
             if (t, v, s) not in done]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool, RECORDS.open("a") as out:
        for record in pool.map(episode, *zip(*units, strict=True)) if units else ():
            out.write(json.dumps(record) + "\n")
            out.flush()
            done[(record["task"], record["value"], record["seed"])] = record
    wall = time.perf_counter() - start
    records = [r for (t, v, s), r in done.items()
               if args.seed_start <= s < args.seed_start + args.scenes]
    RESULTS.write_text("\n".join(summary(records, wall, args.workers)) + "\n")
    print(RESULTS.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
