"""The scripted localization's center errors, measured: where Identify and Grasp start.

Identify-v1 and Grasp-v1 start from candidate centers as a real localization would give them
(world setting ``candidate_start="localization"``): each true center plus an error vector drawn
from this file's measurement. Per object count K, the scripted localization (the paper's method)
runs Localize-v1 on development scenes of the default world; each predicted center is matched
one-to-one to the object it stands for (at the end of the episode, where the objects then lie)
and its error vector, predicted minus true (x, y, m), is kept, outliers included. Writes the
vectors to ``tactofind_envs/components/localization_errors.json`` (read by the tasks) and a summary to
``benchmarks/results/localization_errors.md``.

    python benchmarks/localization_errors.py --scenes 100 --workers 2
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
DATA = ROOT / "tactofind_envs" / "components" / "localization_errors.json"
RESULTS = ROOT / "benchmarks" / "results" / "localization_errors.md"
OBJECT_COUNTS = (1, 3, 5)
SEED_START = 300_000  # development seeds (below 1,000,000): no published scene is measured


def episode(num_objects: int, seed: int) -> dict:
    """One scripted Localize-v1 episode: its matched error vectors and its cost."""
    from tactofind.bench.runner import scripted_episode
    from tactofind_envs.metrics import matched_objects

    info, steps, wall, _, _ = scripted_episode("TactoFind/Localize-v1", "tactofind", seed,
                                               num_objects=num_objects)
    predicted = np.asarray(info["predicted_centers"], float)
    truth = np.asarray(info["true_centers"], float)
    objects = matched_objects(predicted, truth)
    errors = [(predicted[i] - truth[o]).tolist() for i, o in enumerate(objects) if o >= 0]
    return {"num_objects": num_objects, "seed": seed, "errors": errors, "steps": steps,
            "wall": wall, "is_success": bool(info["is_success"])}


def summary_lines(runs: list[dict], wall: float, workers: int) -> list[str]:
    from tactofind.bench.provenance import provenance

    lines = ["# Localization errors: where Identify and Grasp start", "",
             "Scripted localization (the paper's method) on Localize-v1, default world, "
             "development seeds: each predicted center's distance from the object it is matched "
             "to. Identify-v1 and Grasp-v1 (`candidate_start=\"localization\"`, the default) "
             "start from the true centers plus error vectors drawn from these "
             "(`tactofind_envs/components/localization_errors.json`), so that identification and "
             "grasping start where a real localization leaves them, outliers included.", "",
             "| objects | scenes | centers | mean (cm) | median (cm) | 90th pct (cm) | max (cm) "
             "| over 3 cm | over 7.5 cm | localization success | wall s / episode |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k in OBJECT_COUNTS:
        of_k = [r for r in runs if r["num_objects"] == k]
        if not of_k:
            continue
        distances = np.array([np.hypot(*e) for r in of_k for e in r["errors"]]) * 100
        lines.append(
            f"| {k} | {len(of_k)} | {len(distances)} | {distances.mean():.2f} | "
            f"{np.median(distances):.2f} | {np.percentile(distances, 90):.2f} | "
            f"{distances.max():.2f} | {np.mean(distances > 3) * 100:.1f} % | "
            f"{np.mean(distances > 7.5) * 100:.1f} % | "
            f"{np.mean([r['is_success'] for r in of_k]) * 100:.1f} % | "
            f"{np.mean([r['wall'] for r in of_k]):.2f} |")
    lines += ["", "Running the localization itself at every reset instead "
              "(`candidate_start=\"localized\"` in the protocol issue) would add the wall time "
              "per episode above to every Identify and Grasp reset; the drawn errors cost "
              "nothing and keep the outliers.", ""]
    seeds = sorted({r["seed"] for r in runs})
    return lines + provenance(f"{seeds[0]}..{seeds[-1]} per object count", wall,
                              f"{workers} process{'es' if workers > 1 else ''}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=100, help="scenes per object count")
    parser.add_argument("--seed-start", type=int, default=SEED_START,
                        help="first development seed (below 1,000,000)")
    parser.add_argument("--workers", type=int, default=1, help="processes")
    args = parser.parse_args(argv)
    if args.seed_start + args.scenes > EVAL_SEED_START:
        parser.error("--seed-start: the seeds must stay below 1,000,000 (published seeds are "
                     "never measured for tuning)")
    units = [(k, s) for k in OBJECT_COUNTS
             for s in range(args.seed_start, args.seed_start + args.scenes)]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(episode, *zip(*units, strict=True)))
    wall = time.perf_counter() - start
    DATA.write_text(json.dumps({
        "about": "scripted Localize-v1 error vectors (predicted minus true center, x y m) per "
                 "object count, development seeds; benchmarks/localization_errors.py",
        "seeds": [args.seed_start, args.seed_start + args.scenes - 1],
        "errors": {str(k): [[round(v, 6) for v in e] for r in runs if r["num_objects"] == k
                            for e in r["errors"]] for k in OBJECT_COUNTS},
    }, indent=None) + "\n")
    RESULTS.write_text("\n".join(summary_lines(runs, wall, args.workers)) + "\n")
    print(RESULTS.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
