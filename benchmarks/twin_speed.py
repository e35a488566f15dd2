"""Env steps per second of the kinematic twin against physics, one core, in one run.

Localize-v1 and Identify-v1 in primitive control on the committed mesh ``train`` split, with
random valid macro actions (uniform over ``action_masks()``, numpy ``default_rng(seed)``) as a
learner's exploration would take them. Each row measures both fidelities in this process,
one after the other, on the same seeds. Rates are per CPU second of this single-threaded
process (``time.process_time``), so other jobs on the machine do not inflate them; wall-clock
rates are given beside them. ``step`` rates count ``env.step`` only; ``with resets`` adds the
resets the episodes needed (scene compile on a new object set, placement, the 0.3 s physics
settle that both fidelities share, and Identify's target presentation).

The twin's step time is then broken down by a profile (cProfile, cumulative time of the
named functions as a share of all ``env.step`` time).

    python benchmarks/twin_speed.py --twin-steps 3000 --physics-steps 150 --repeats 3
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "twin_speed.md"
TASKS = ("TactoFind/Localize-v1", "TactoFind/Identify-v1")
TARGETS = {"TactoFind/Localize-v1": 5000, "TactoFind/Identify-v1": 1000}
# (label, function name as cProfile shows it, file suffix) for the twin's breakdown
PARTS = (
    ("World.probe on GeometricMotion (rays, state writes)", "probe", "world/base.py"),
    ("World.tap on GeometricMotion (approach, sweep, state writes)", "tap", "world/base.py"),
    ("  of which mj_multiRay", "<built-in method mujoco._functions.mj_multiRay>", ""),
    ("  of which FingerSweep.sweep (mj_geomDistance loop)", "sweep", "kinematic_geometry.py"),
    ("  of which mj_kinematics (state writes)", "<built-in method mujoco._functions.mj_kinematics>", ""),
    ("Localize: K-means answer after a new occupied cell (_center_loss)", "_center_loss",
     "tasks/localize.py"),
    ("  of which metrics.fast_kmeans_centers", "fast_kmeans_centers", "metrics.py"),
    ("  of which scikit-learn KMeans.fit", "fit", "sklearn/cluster/_kmeans.py"),
    ("Localize: end-of-episode scores (_end_metrics)", "_end_metrics", "tasks/localize.py"),
    ("task observation (_task_observation)", "_task_observation", ""),
    ("action validation", "validate_action", "base_env.py"),
)


def make(task: str, fidelity: str):
    import gymnasium as gym

    import tactofind_envs  # noqa: F401

    return gym.make(task, fidelity=fidelity)


def measure(task: str, fidelity: str, steps: int, seed: int, profile: bool = False,
            without_kmeans: bool = False):
    env = make(task, fidelity)
    base = env.unwrapped
    if without_kmeans:  # diagnostic: Localize's K-means (reward and answer) off: not the env
        base.map.cluster = lambda k, fast=False: np.zeros((k, 2))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    for _ in range(min(50, steps // 10)):  # warm caches (compiled scenes, sweep tables)
        _, _, terminated, truncated, _ = env.step(int(rng.choice(np.flatnonzero(base.action_masks()))))
        if terminated or truncated:
            env.reset()
    profiler = cProfile.Profile() if profile else None
    cpu_step = wall_step = cpu_reset = wall_reset = 0.0
    episodes = 0
    for _ in range(steps):
        action = int(rng.choice(np.flatnonzero(base.action_masks())))
        c, w = time.process_time(), time.perf_counter()
        if profiler:
            profiler.enable()
        _, _, terminated, truncated, _ = env.step(action)
        if profiler:
            profiler.disable()
        cpu_step += time.process_time() - c
        wall_step += time.perf_counter() - w
        if terminated or truncated:
            c, w = time.process_time(), time.perf_counter()
            env.reset()
            cpu_reset += time.process_time() - c
            wall_reset += time.perf_counter() - w
            episodes += 1
    env.close()
    return {"steps": steps, "episodes": episodes, "cpu_step": cpu_step, "wall_step": wall_step,
            "cpu_reset": cpu_reset, "wall_reset": wall_reset, "profile": profiler}


def median_run(task: str, fidelity: str, steps: int, seed: int, runs: int, **options):
    """``measure`` ``runs`` times (the same seed: the same work); the run of median step rate
    and a note of the spread of the step rates when there are several."""
    results = sorted((measure(task, fidelity, steps, seed, **options) for _ in range(runs)),
                     key=lambda r: r["steps"] / r["cpu_step"])
    if runs == 1:
        return results[0], ""
    low, high = (results[i]["steps"] / results[i]["cpu_step"] for i in (0, -1))
    return results[(runs - 1) // 2], f" x {runs} (step rate {low:.0f}-{high:.0f})"


def macro_rate(task: str, calls: int, seed: int) -> float:
    """Macro actions per CPU second of the twin's world alone (no env step around it):
    probes of random cells (Localize) or taps of random candidates at random levels
    (Identify), on one reset scene."""
    env = make(task, "kinematic")
    base = env.unwrapped
    env.reset(seed=seed)
    world, rng = base.world, np.random.default_rng(seed)
    if task.endswith("Localize-v1"):
        cells = base.grid.centers[rng.integers(len(base.grid.centers), size=calls)]
        start = time.process_time()
        for xy in cells:
            world.probe(xy)
    else:
        picks = rng.integers(base.num_objects, size=calls)
        levels = rng.integers(0, 12, size=calls)
        centers = [b.center.copy() for b in base.taps.buffers]
        start = time.process_time()
        for j, level in zip(picks, levels, strict=True):
            world.tap(centers[j], int(level))
    rate = calls / (time.process_time() - start)
    env.close()
    return rate


def breakdown(profiler, total: float) -> list[tuple[str, float]]:
    stats = pstats.Stats(profiler).stats  # {(file, line, name): (cc, nc, tt, ct, callers)}
    rows = []
    for label, name, suffix in PARTS:
        cum = sum(v[3] for (f, _, n), v in stats.items()
                  if n == name and (not suffix or f.replace(os.sep, "/").endswith(suffix)))
        if cum > 0:
            rows.append((label, cum / total))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twin-steps", type=int, default=3000)
    parser.add_argument("--physics-steps", type=int, default=150)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3,
                        help="twin runs per row (same seed, same work): the median is reported")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tactofind.bench.provenance import provenance
    from tactofind_envs.atomic import atomic_write

    start = time.perf_counter()
    load = os.getloadavg()[0]
    lines = ["# Kinematic twin vs physics: env steps per second, one core", "",
             "Random valid primitive actions, mesh `train` split, default scenario; both "
             "fidelities measured in this run, one process. Rates per CPU second of the "
             "process (wall-clock rates in brackets).", "",
             "| task | fidelity | steps | step rate (steps/s) | with resets (steps/s) | "
             "reset (ms, mean) | target | twin / physics |",
             "|---|---|---|---|---|---|---|---|"]
    profiles = {}
    for task in TASKS:
        rates = {}
        for fidelity, steps in (("physics", args.physics_steps), ("kinematic", args.twin_steps)):
            runs = args.repeats if fidelity == "kinematic" else 1
            r, spread = median_run(task, fidelity, steps, args.seed, runs)
            step_rate = r["steps"] / r["cpu_step"]
            with_resets = r["steps"] / (r["cpu_step"] + r["cpu_reset"])
            wall_rate = r["steps"] / r["wall_step"]
            wall_resets = r["steps"] / (r["wall_step"] + r["wall_reset"])
            reset_ms = 1000 * r["cpu_reset"] / max(r["episodes"], 1)
            rates[fidelity] = step_rate
            target = f"≥ {TARGETS[task]}" if fidelity == "kinematic" else ""
            ratio = f"{step_rate / rates['physics']:.0f}x" if fidelity == "kinematic" else ""
            lines.append(f"| {task} | {fidelity} | {steps}{spread} | {step_rate:.0f} ({wall_rate:.0f}) | "
                         f"{with_resets:.0f} ({wall_resets:.0f}) | {reset_ms:.0f} | {target} | {ratio} |")
            print(lines[-1], flush=True)
        if task.endswith("Localize-v1"):
            for label, option in (("diagnostic: K-means off", {"without_kmeans": True}),):
                r, spread = median_run(task, "kinematic", args.twin_steps, args.seed,
                                       args.repeats, **option)
                lines.append(
                    f"| {task} | kinematic, {label} | {r['steps']}{spread} | "
                    f"{r['steps'] / r['cpu_step']:.0f} ({r['steps'] / r['wall_step']:.0f}) | "
                    f"{r['steps'] / (r['cpu_step'] + r['cpu_reset']):.0f} "
                    f"({r['steps'] / (r['wall_step'] + r['wall_reset']):.0f}) | "
                    f"{1000 * r['cpu_reset'] / max(r['episodes'], 1):.0f} | | |")
                print(lines[-1], flush=True)
        rate = macro_rate(task, args.twin_steps, args.seed)
        what = "probes" if task.endswith("Localize-v1") else "taps"
        lines.append(f"| {task} | kinematic world alone: {what} (no env step) | {args.twin_steps} | "
                     f"{rate:.0f} {what}/s | | | | |")
        print(lines[-1], flush=True)
        prof = measure(task, "kinematic", args.twin_steps, args.seed + 1, profile=True)
        profiles[task] = (breakdown(prof["profile"], _profiled_total(prof["profile"])),
                          prof["steps"] / prof["cpu_step"])
    lines += ["", f"Twin rows: {args.repeats} runs of the same steps (same seed); the table "
              "gives the run of median step rate, the steps column the range of the step "
              "rates. Diagnostic rows are not the env. Localize's progress reward runs a "
              "K-means of the map (`metrics.fast_kmeans_centers`, numpy) after every probe that "
              "marks a new cell (`LocalizeEnv._center_loss`), and the episode's answer is the "
              "same K-means of the final map (kept from the last probe). *K-means off*: "
              "`OccupancyMap.cluster` (the progress reward's and the episode answer's K-means) "
              "replaced by zeros, what the twin and the rest of the step cost without it. "
              "*World alone*: `KinematicWorld.probe` / `.tap` called directly on one scene "
              "(random cells; random candidates and levels 0-11).", "",
              "## Where the twin's step time goes (cProfile, share of `env.step` time)", ""]
    for task, (rows, rate) in profiles.items():
        lines += [f"{task} (profiled run: {rate:.0f} steps/s under the profiler's overhead):", "",
                  "| part | share of step time |", "|---|---|"]
        lines += [f"| {label} | {100 * share:.0f} % |" for label, share in rows]
        lines.append("")
    lines += [f"Machine load average when the run started: {load:.1f} on {os.cpu_count()} CPUs "
              "(other jobs ran beside it; CPU-second rates are not inflated by them, but cache "
              "contention remains).", "",
              *provenance(f"{args.seed} (env and action generator), profiled run {args.seed + 1}",
                          time.perf_counter() - start, "1 process")]
    atomic_write(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines))


def _profiled_total(profiler) -> float:
    stats = pstats.Stats(profiler).stats
    return sum(v[3] for (f, _, n), v in stats.items() if n == "step" and f.endswith("base_env.py"))


if __name__ == "__main__":
    main()
