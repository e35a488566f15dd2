"""Table VI of the paper (simulation): the full scripted retrieval on Retrieve-v0.

Scenes of 3 novel objects (``val`` split). Per scene, from the episode's final ``info``: overall
success (the target lifted 10 cm and held 1 s), localization success and center error after
clustering, ``identified`` (the grasped candidate's center lay within 7.5 cm of the target), the
paper's ``localized_and_identified`` (both), successful taps, probes, displacement; and the
wall time.
"""

from __future__ import annotations

import time

from tactofind.bench.common import fmt_mean_se, run_episode, single_threaded

NAME = "retrieval"
CONFIG = {"env": "TactoFind/Retrieve-v0", "object_split": "val"}
ROW = "ours"
METRICS = {"is_success": bool, "localized": bool, "center_error": float, "identified": bool,
           "localized_and_identified": bool, "grasped_index": int, "target_index": int,
           "successful_taps": int, "probes": int, "displacement": float}
DEFAULTS = {bool: False, int: None, float: None}  # None: null in the JSON, NaN in means


def units(scenes: int, seed_start: int) -> list[dict]:
    return [{"row": ROW, "seed": seed} for seed in range(seed_start, seed_start + scenes)]


def run_unit(unit: dict) -> dict:
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_policies import scripted_policy

    single_threaded()
    env = gym.make(CONFIG["env"], object_split=CONFIG["object_split"])
    try:
        policy = scripted_policy(env)
        start = time.perf_counter()
        info, steps = run_episode(env, policy, unit["seed"])
        wall = time.perf_counter() - start
    finally:
        env.close()
    record = {"row": ROW, "seed": unit["seed"], "steps": int(steps), "wall": wall}
    for key, kind in METRICS.items():  # an episode cut by the time limit lacks them
        record[key] = kind(info[key]) if key in info else DEFAULTS[kind]
    return record


def render(records: list[dict], units_: list[dict]) -> list[str]:
    col = lambda key, rs=records: [r[key] for r in rs]  # noqa: E731
    pct = lambda values: fmt_mean_se(values, 100, 1, "%")  # noqa: E731
    identified = [r for r in records if r["identified"]]
    return [
        f"# Full retrieval (paper Table VI, simulation), Retrieve-v0, 3 "
        f"`{CONFIG['object_split']}` objects", "",
        "| metric | ours | paper (sim) |", "|---|---|---|",
        f"| overall: target lifted 10 cm for 1 s | {pct(col('is_success'))} | - |",
        f"| localized and identified (paper's overall) | {pct(col('localized_and_identified'))} "
        "| 76.8 ± 2.3 % |",
        f"| localization | {pct(col('localized'))} | 91.3 ± 1.7 % |",
        f"| center error | {fmt_mean_se(col('center_error'), 100, 1, 'cm')} | - |",
        f"| identified (grasped candidate within 7.5 cm of the target) "
        f"| {pct(col('identified'))} | - |",
        f"| grasp success when identified | {pct(col('is_success', identified))} | - |",
        f"| successful taps | {fmt_mean_se(col('successful_taps'), 1, 1)} | - |",
        f"| probes | {fmt_mean_se(col('probes'), 1, 1)} | - |",
        f"| mean displacement | {fmt_mean_se(col('displacement'), 100, 2, 'cm')} | - |",
        f"| wall time per retrieval | {fmt_mean_se(col('wall'), 1, 1, 's')} | - |",
        f"| episodes | {len(records)} | |", "",
        "Mean ± standard error over episodes; the metrics are Retrieve-v0's final `info`.",
    ]
