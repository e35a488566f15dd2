"""Table VI of the paper (simulation): the full scripted retrieval on Retrieve-v0.

Scenes of 3 novel objects (``val`` split) seeded 0..N-1. Reports the overall success (target
lifted 10 cm and held 1 s), localization success, identification success (the grasped
candidate was the target, i.e. the paper's "identified and localized"), grasp success given a
correct identification, and wall time per retrieval.

    python benchmarks/retrieval_table.py --episodes 200
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from common import mean_se, parallel, provenance, write_markdown

RESULTS = Path(__file__).resolve().parent / "results" / "retrieval.md"


def run_retrieval(job):
    seed, split = job
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_policies import scripted_policy
    from tactofind_policies.base import run_episode

    env = gym.make("TactoFind/Retrieve-v0", object_split=split)
    policy = scripted_policy(env)
    start = time.perf_counter()
    info, _ = run_episode(env, policy, seed)
    base = env.unwrapped
    chosen = policy.identify.last_choice
    truth = base.initial_object_positions[:, :2]
    centre = base.buffers[chosen].centre if chosen is not None else np.full(2, np.inf)
    identified = int(np.argmin(np.linalg.norm(truth - centre, axis=1))) == base.target_index
    env.close()
    return (bool(info["is_success"]), bool(info["localized"]), bool(identified),
            info["displacement"], time.perf_counter() - start)


def write_table(results: list, episodes: int, split: str, wall: float) -> None:
    r = np.array(results, float)
    succ, loc, ident, disp, secs = (mean_se(r[:, i]) for i in range(5))
    grasp_given_id = mean_se(r[r[:, 2] == 1, 0])
    pct = lambda m: f"{100 * m[0]:.1f} ± {100 * m[1]:.1f} %"  # noqa: E731
    lines = [f"# Full retrieval (paper Table VI, simulation), Retrieve-v0, 3 `{split}` objects", "",
             "| metric | ours | paper (sim) |", "|---|---|---|",
             f"| overall: target lifted 10 cm for 1 s | {pct(succ)} | - (grasping not simulated) |",
             f"| localized and identified (paper's overall) | {pct(ident)} | 76.8 ± 2.3 % |",
             f"| localization | {pct(loc)} | 91.3 ± 1.7 % |",
             f"| grasp success when identified | {pct(grasp_given_id)} | - |",
             f"| mean displacement | {100 * disp[0]:.2f} ± {100 * disp[1]:.2f} cm | - |",
             f"| wall time per retrieval | {secs[0]:.1f} ± {secs[1]:.1f} s | - |",
             f"| episodes | {len(r)} | |", "",
             "Identification: the candidate the policy named lies nearest to the target's true "
             "centre. Mean ± standard error over episodes.", "",
             provenance(f"0..{episodes - 1}", wall)]
    write_markdown(RESULTS, lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--split", default="val", choices=("train", "val", "test"))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    results = []
    start = time.perf_counter()
    jobs = [(seed, args.split) for seed in range(args.episodes)]
    for n, out in enumerate(parallel(run_retrieval, jobs, args.jobs), 1):
        results.append(out)
        if n % 10 == 0 or n == len(jobs):
            write_table(results, args.episodes, args.split, time.perf_counter() - start)
            print(f"{n}/{len(jobs)} episodes", flush=True)


if __name__ == "__main__":
    main()
