"""Tables I and V of the paper: localization success, centre error and displacement.

Rows: grid probing + K-means (ours) and the particle-filter baseline with 1 and 3 objects
(Table I), and ours at friction 0.5 / 0.25 / 0.1 (Table V). Scenes are drawn from the novel
``test`` split, seeded 0..N-1 per row; both cores run scenes in parallel.

    python benchmarks/localization_tables.py --scenes 200
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from common import mean_se, parallel, provenance, write_markdown

RESULTS = Path(__file__).resolve().parent / "results" / "localization.md"
RECORD = ("seed", "success", "center_error", "displacement", "wall")  # raw per-scene fields
PAPER = {  # Table I and V of the paper (simulation)
    "ours, 1 object": "99.2 ± 0.2 % | 3.2 ± 0.1 cm | 1.8 ± 0.1 cm",
    "particle filter, 1 object": "94.6 ± 0.6 % | 4.5 ± 0.3 cm | 1.5 ± 0.1 cm",
    "ours, 3 objects (mu 0.5)": "91.3 ± 1.7 % | 3.6 ± 0.2 cm | 1.7 ± 0.1 cm",
    "particle filter, 3 objects": "52.8 ± 1.4 % | 6.4 ± 0.1 cm | 2.4 ± 0.1 cm",
    "ours, 3 objects, mu 0.25": "82.6 ± 1.8 % | - | -",
    "ours, 3 objects, mu 0.1": "17.3 ± 1.7 % | - | -",
}
MAIN_ROWS = ("ours, 1 object", "ours, 3 objects (mu 0.5)")
ROWS = {  # name -> (num_objects, friction, variant)
    "ours, 1 object": (1, 0.5, "tactofind"),
    "ours, 3 objects (mu 0.5)": (3, 0.5, "tactofind"),
    "particle filter, 1 object": (1, 0.5, "particle_filter"),
    "particle filter, 3 objects": (3, 0.5, "particle_filter"),
    "ours, 3 objects, mu 0.25": (3, 0.25, "tactofind"),
    "ours, 3 objects, mu 0.1": (3, 0.1, "tactofind"),
}


def run_scene(job):
    row, seed = job
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_envs.metrics import localization_metrics
    from tactofind_policies import scripted_policy
    from tactofind_policies.base import run_episode

    num_objects, friction, variant = ROWS[row]
    env = gym.make("TactoFind/Localize-v0", num_objects=num_objects, friction=friction,
                   object_split="test")
    policy = scripted_policy(env, variant)
    start = time.perf_counter()
    info, _ = run_episode(env, policy, seed)
    wall = time.perf_counter() - start
    if variant == "particle_filter":  # the filter answers with its own estimate
        truth = np.c_[info["true_centers"], np.zeros(num_objects)]
        info.update(localization_metrics(policy.estimate(), truth))
    env.close()
    return row, seed, bool(info["is_success"]), info["center_error"], info["displacement"], wall


def write_table(results: dict, counts: dict, wall: float, out: Path = RESULTS) -> None:
    lines = ["# Localization (paper Tables I and V), novel `test` objects", "",
             "| method | success | centre error | displacement | scenes | wall s/scene "
             "| paper (success, error, displacement) |",
             "|---|---|---|---|---|---|---|"]
    for row in ROWS:
        got = results.get(row, [])
        if not got:
            continue
        s, e, d, w = (mean_se([g[i] for g in got]) for i in (2, 3, 4, 5))
        lines.append(f"| {row} | {100 * s[0]:.1f} ± {100 * s[1]:.1f} % | {100 * e[0]:.1f} ± "
                     f"{100 * e[1]:.1f} cm | {100 * d[0]:.2f} ± {100 * d[1]:.2f} cm | {len(got)} | "
                     f"{w[0]:.1f} | {PAPER[row]} |")
    lines += ["", "Mean ± standard error over scenes. Success: every true centre matched one-to-one "
              "within 7.5 cm. Displacement: mean horizontal motion of the objects.", "",
              provenance(", ".join(f"{row}: 0..{n - 1}" for row, n in counts.items()), wall)]
    write_markdown(out, lines)
    raw = {row: [dict(zip(RECORD, r[1:], strict=True)) for r in got] for row, got in results.items()}
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(raw, indent=1))
    tmp.replace(out.with_suffix(".json"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200,
                        help="scenes per row of ours at mu 0.5 (Table I's targets)")
    parser.add_argument("--other-scenes", type=int, default=None,
                        help="scenes per row for the particle filter and friction rows "
                             "(default: --scenes)")
    parser.add_argument("--rows", nargs="*", default=list(ROWS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=RESULTS,
                        help="markdown table; the raw per-scene records go beside it as .json")
    args = parser.parse_args()
    other = args.scenes if args.other_scenes is None else args.other_scenes
    counts = {row: args.scenes if row in MAIN_ROWS else other for row in args.rows}
    jobs = [(row, seed) for seed in range(max(counts.values()))  # rows interleaved
            for row in args.rows if seed < counts[row]]
    results: dict = {}
    start = time.perf_counter()
    for n, out in enumerate(parallel(run_scene, jobs, args.jobs), 1):
        results.setdefault(out[0], []).append(out)
        if n % len(args.rows) == 0 or n == len(jobs):
            write_table(results, counts, time.perf_counter() - start, args.out)
            print(f"{n}/{len(jobs)} scenes", flush=True)


if __name__ == "__main__":
    main()
