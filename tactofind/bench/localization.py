"""Tables I and V of the paper: localization success, center error and displacement.

Rows: grid probing + K-means (ours) and the particle-filter baseline with 1 and 3 objects
(Table I), and ours at friction 0.5 / 0.25 / 0.1 (Table V), on Localize-v0 with objects of the
novel ``test`` split. Every row runs the same seeds.
"""

from __future__ import annotations

import time

import numpy as np

from tactofind.bench.common import fmt_mean_se, run_episode

NAME = "localization"
CONFIG = {"env": "TactoFind/Localize-v0", "object_split": "test"}
PAPER = {  # Tables I and V of the paper (simulation): success, error, displacement
    "ours, 1 object": "99.2 ± 0.2 % | 3.2 ± 0.1 cm | 1.8 ± 0.1 cm",
    "particle filter, 1 object": "94.6 ± 0.6 % | 4.5 ± 0.3 cm | 1.5 ± 0.1 cm",
    "ours, 3 objects (mu 0.5)": "91.3 ± 1.7 % | 3.6 ± 0.2 cm | 1.7 ± 0.1 cm",
    "particle filter, 3 objects": "52.8 ± 1.4 % | 6.4 ± 0.1 cm | 2.4 ± 0.1 cm",
    "ours, 3 objects, mu 0.25": "82.6 ± 1.8 % | - | -",
    "ours, 3 objects, mu 0.1": "17.3 ± 1.7 % | - | -",
}
ROWS = {  # name -> (num_objects, friction, policy variant)
    "ours, 1 object": (1, 0.5, "tactofind"),
    "ours, 3 objects (mu 0.5)": (3, 0.5, "tactofind"),
    "particle filter, 1 object": (1, 0.5, "particle_filter"),
    "particle filter, 3 objects": (3, 0.5, "particle_filter"),
    "ours, 3 objects, mu 0.25": (3, 0.25, "tactofind"),
    "ours, 3 objects, mu 0.1": (3, 0.1, "tactofind"),
}


def units(scenes: int, seed_start: int, rows: tuple | None = None) -> list[dict]:
    """Rows interleaved seed by seed, so a partial run covers every row."""
    rows = tuple(rows or ROWS)
    unknown = set(rows) - set(ROWS)
    if unknown:
        raise ValueError(f"unknown localization rows {sorted(unknown)}; rows: {list(ROWS)}")
    return [{"row": row, "seed": seed} for seed in range(seed_start, seed_start + scenes)
            for row in rows]


def run_unit(unit: dict) -> dict:
    import gymnasium as gym

    import tactofind_envs  # noqa: F401  (registers the ids in a fresh worker)
    from tactofind_envs.metrics import localization_metrics
    from tactofind_policies import scripted_policy

    num_objects, friction, variant = ROWS[unit["row"]]
    env = gym.make(CONFIG["env"], num_objects=num_objects, friction=friction,
                   object_split=CONFIG["object_split"])
    try:
        policy = scripted_policy(env, variant)
        start = time.perf_counter()
        info, steps = run_episode(env, policy, unit["seed"])
        wall = time.perf_counter() - start
        if variant == "particle_filter":  # the filter answers with its own estimate
            truth = np.c_[info["true_centers"], np.zeros(num_objects)]
            info = {**info, **localization_metrics(policy.estimate(), truth)}
    finally:
        env.close()
    return {"row": unit["row"], "seed": unit["seed"], "is_success": bool(info["is_success"]),
            "center_error": float(info["center_error"]),
            "displacement": float(info["displacement"]), "probes": int(info["probes"]),
            "steps": int(steps), "wall": wall}


def render(records: list[dict], units_: list[dict]) -> list[str]:
    lines = ["# Localization (paper Tables I and V), Localize-v0, novel `test` objects", "",
             "| method | success | center error | displacement | probes | scenes | wall s/scene "
             "| paper (success, error, displacement) |", "|---|---|---|---|---|---|---|---|"]
    for row in ROWS:
        got = [r for r in records if r["row"] == row]
        if not got:
            continue
        col = lambda key, got=got: [r[key] for r in got]  # noqa: E731
        lines.append(f"| {row} | {fmt_mean_se(col('is_success'), 100, 1, '%')} "
                     f"| {fmt_mean_se(col('center_error'), 100, 1, 'cm')} "
                     f"| {fmt_mean_se(col('displacement'), 100, 2, 'cm')} "
                     f"| {fmt_mean_se(col('probes'), 1, 1)} | {len(got)} "
                     f"| {np.mean(col('wall')):.1f} | {PAPER[row]} |")
    lines += ["", "Mean ± standard error over scenes. Success: every true center matched "
              "one-to-one within 7.5 cm (`tactofind_envs.metrics.SUCCESS_RADIUS`). "
              "Displacement: mean horizontal motion of the objects."]
    return lines
