"""Scaling of one table on this machine: local 1 worker, local 2 workers, Ray 2 workers.

Runs the localization table (``tactofind.bench.localization``, its four "ours" rows by default)
on the same seeds with each configuration one after another in this one process, checks that
the three give identical records (timing aside), and measures Ray's cost per task (no-op tasks
through the same pool code) and its start-up. Writes ``benchmarks/results/scaling.json`` (the
records of every configuration plus the overhead samples) and ``scaling.md``, generated from it.

    python benchmarks/scaling.py --scenes 5
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from tactofind.bench import localization
from tactofind.bench.provenance import provenance
from tactofind.bench.records import plain, without_timing
from tactofind.bench.runner import run_table
from tactofind.jobs import make_pool
from tactofind_envs.atomic import atomic_write
from tactofind_envs.seeds import EVAL_SEED_START

RESULTS = Path(__file__).resolve().parent / "results" / "scaling.md"
ROWS = ("ours, 1 object", "ours, 3 objects (mu 0.5)", "ours, 3 objects, mu 0.25",
        "ours, 3 objects, mu 0.1")
CONFIGS = (("local", 1), ("local", 2), ("ray", 2))
NOOP_TASKS = 200
PLAN_SCENES = 10_000
PLAN_NODES = ((1, 2), (4, 16), (16, 16), (64, 16))  # (nodes, CPUs per node)


def noop(x):
    return x


def overhead(backend: str, workers: int) -> dict:
    """Start-up, and per-task cost of no-op units: sequential round trips and a batch."""
    t0 = time.perf_counter()
    with make_pool(backend, workers) as pool:
        started = time.perf_counter() - t0
        list(pool.imap_unordered(noop, range(workers)))  # warm the workers
        t1 = time.perf_counter()
        for i in range(20):
            list(pool.imap_unordered(noop, [i]))
        round_trip = (time.perf_counter() - t1) / 20
        t2 = time.perf_counter()
        list(pool.imap_unordered(noop, range(NOOP_TASKS)))
        batch = (time.perf_counter() - t2) / NOOP_TASKS
    return {"backend": backend, "workers": workers, "start_s": started,
            "round_trip_s": round_trip, "batch_per_task_s": batch}


def measure(scenes: int, seed_start: int, repeats: int) -> dict:
    runs = []
    for repeat, (backend, workers) in [(r, c) for r in range(repeats) for c in CONFIGS]:
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        with make_pool(backend, workers) as pool, tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter() - t0
            result = run_table(localization, scenes, seed_start, pool, tmp, progress=False,
                               fresh=True, rows=ROWS)
            describe = pool.describe()
        runs.append({"backend": backend, "workers": workers, "repeat": repeat, "describe": describe,
                     "load_average_at_start": load, "pool_start_s": started,
                     "table_wall_s": result["wall"], "records": result["records"]})
        print(f"{backend} x{workers} round {repeat + 1}: {result['wall']:.1f} s", flush=True)
    over = [overhead("local", 2), overhead("ray", 2)]
    return plain({"table": "localization", "rows": ROWS, "scenes": scenes, "repeats": repeats,
                  "seed_start": seed_start, "runs": runs, "overhead": over})


def render(data: dict, wall: float) -> list[str]:
    every = data["runs"]
    units = len(every[0]["records"])
    same = all([without_timing(r) for r in run["records"]] ==
               [without_timing(r) for r in every[0]["records"]] for run in every)
    # Per configuration, its fastest repeat (the one least slowed by other work on the machine).
    runs = [min((r for r in every if (r["backend"], r["workers"]) == c),
                key=lambda r: r["table_wall_s"]) for c in CONFIGS]
    base = runs[0]["table_wall_s"]
    lines = [f"# Scaling: the localization table, {units} scenes "
             f"({data['scenes']} seeds x {len(data['rows'])} rows), on this machine", "",
             f"Configurations run in turn, {data.get('repeats', 1)} round(s); each row is a "
             "configuration's fastest round (every round is in scaling.json).", "",
             "| backend | workers | table wall s | speed-up vs local 1 | efficiency "
             "| unit CPU s | CPU share of workers | pool start s | load average at start |",
             "|---|---|---|---|---|---|---|---|---|"]
    for run in runs:
        speed = base / run["table_wall_s"]
        cpu = sum(r["cpu"] for r in run["records"])
        share = cpu / (run["table_wall_s"] * run["workers"])
        lines.append(f"| {run['backend']} | {run['workers']} | {run['table_wall_s']:.1f} "
                     f"| {speed:.2f} | {speed / run['workers']:.2f} | {cpu:.1f} | {share:.2f} "
                     f"| {run['pool_start_s']:.1f} | {run['load_average_at_start']:.2f} |")
    ratio = runs[1]["table_wall_s"] / runs[2]["table_wall_s"]
    lines += ["", "All rounds, table wall s: " + "; ".join(
        f"{r['backend']} x{r['workers']} round {r['repeat'] + 1}: {r['table_wall_s']:.1f}"
        for r in every) + ".", "",
        f"Ray 2 / local 2 speed ratio: {ratio:.2f}. Records identical in every run "
        f"(timing fields aside): {'yes' if same else 'NO'}.", "",
              f"Per-task cost of a no-op unit ({NOOP_TASKS} in a batch; 20 one at a time):", "",
              "| backend | workers | start s | round trip ms | per task in a batch ms |",
              "|---|---|---|---|---|"]
    for o in data["overhead"]:
        lines.append(f"| {o['backend']} | {o['workers']} | {o['start_s']:.2f} "
                     f"| {1e3 * o['round_trip_s']:.2f} | {1e3 * o['batch_per_task_s']:.2f} |")
    one = runs[0]["records"]
    per_row = {row: float(np.mean([r["cpu"] for r in one if r["row"] == row]))
               for row in data["rows"]}
    cpu_s = sum(per_row.values()) * PLAN_SCENES
    ray = runs[2]  # whole-table efficiency: CPU time of one worker over Ray's worker time
    eff = runs[0]["table_wall_s"] / (ray["table_wall_s"] * ray["workers"])
    lines += ["", "Efficiency: speed-up / workers. CPU share: the units' CPU seconds over "
              "workers x table wall (below 1 when the workers wait, or share the cores with "
              "other processes).", "", "Measured CPU cost per scene (local, 1 worker): "
              + ", ".join(f"{row} {s:.2f} s" for row, s in per_row.items()) + ".", "",
              f"Projection for {PLAN_SCENES:,} scenes per row of these rows "
              f"({PLAN_SCENES * len(per_row):,} units, {cpu_s / 3600:.1f} CPU hours), at the "
              f"parallel efficiency of Ray's whole table here ({eff:.2f}; local 1 worker wall "
              "over Ray wall x workers):", "",
              "| nodes | CPUs per node | expected wall | at efficiency 1 |", "|---|---|---|---|"]
    for nodes, cpus in PLAN_NODES:
        hours = cpu_s / (nodes * cpus) / 3600
        lines.append(f"| {nodes} | {cpus} | {hours / eff:.2f} h | {hours:.2f} h |")
    lines += ["", *provenance(f"{data['seed_start']}..{data['seed_start'] + data['scenes'] - 1} "
                              "per row", wall, "; ".join(r["describe"] for r in runs))]
    lines += ["- load average (1 min) at the start of each run: "
              + ", ".join(f"{r['load_average_at_start']:.1f}" for r in every)]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=5, help="seeds per row")
    parser.add_argument("--seed-start", type=int, default=EVAL_SEED_START)
    parser.add_argument("--repeats", type=int, default=2, help="rounds of the three configurations")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--render-only", action="store_true",
                        help="rewrite the .md from the .json without running")
    args = parser.parse_args()
    records = args.out.with_suffix(".json")
    start = time.perf_counter()
    if args.render_only:
        data = json.loads(records.read_text())
    else:
        data = measure(args.scenes, args.seed_start, args.repeats)
        data["wall_s"] = time.perf_counter() - start
        atomic_write(records, json.dumps(data, indent=1) + "\n")
    text = "\n".join(render(data, data["wall_s"])) + "\n"
    atomic_write(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
