"""Table VI of the paper (simulation): the full scripted retrieval on Retrieve-v0.

Scenes of 3 novel objects (``val`` split). Per scene: overall success (the target lifted 10 cm
and held 1 s), localization success and center error after clustering, identification (the
candidate the policy named lies nearest to the target's true center), the paper's "localized and
identified" (localization succeeded and the named candidate lies within 7.5 cm of the target's
true center), successful taps, probes, displacement and wall time.
"""

from __future__ import annotations

import time

import numpy as np

from tactofind.bench.common import fmt_mean_se, run_episode, single_threaded

NAME = "retrieval"
CONFIG = {"env": "TactoFind/Retrieve-v0", "object_split": "val"}
ROW = "ours"


class _LastObservation:
    """A policy wrapper that remembers the last observation it acted on."""

    def __init__(self, policy):
        self.policy, self.obs = policy, None

    def reset(self):
        self.policy.reset()

    def predict(self, observation, *args, **kwargs):
        self.obs = observation
        return self.policy.predict(observation, *args, **kwargs)


def _candidate_centers(obs) -> np.ndarray:
    key = "candidate_centers" if "candidate_centers" in obs else "candidate_centres"
    return np.asarray(obs[key], float).reshape(-1, 2)


def units(scenes: int, seed_start: int) -> list[dict]:
    return [{"row": ROW, "seed": seed} for seed in range(seed_start, seed_start + scenes)]


def run_unit(unit: dict) -> dict:
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_envs.metrics import SUCCESS_RADIUS
    from tactofind_policies import scripted_policy

    single_threaded()
    env = gym.make(CONFIG["env"], object_split=CONFIG["object_split"])
    try:
        policy = _LastObservation(scripted_policy(env))
        start = time.perf_counter()
        info, steps = run_episode(env, policy, unit["seed"])
        wall = time.perf_counter() - start
        truth = np.asarray(env.unwrapped.initial_object_positions, float)[:, :2]
        target = int(info["target_index"]) if "target_index" in info else env.unwrapped.target_index
    finally:
        env.close()
    chosen = policy.policy.identify.last_choice
    named = _candidate_centers(policy.obs)[chosen] if chosen is not None else np.full(2, np.inf)
    identified = bool(int(np.argmin(np.linalg.norm(truth - named, axis=1))) == target)
    near_target = bool(np.linalg.norm(truth[target] - named) <= SUCCESS_RADIUS)
    return {"row": ROW, "seed": unit["seed"], "is_success": bool(info.get("is_success", False)),
            "localized": bool(info.get("localized", False)),
            "center_error": float(info.get("center_error", np.nan)),
            "identified": identified,
            "localized_and_identified": bool(info.get("localized", False)) and near_target,
            "grasped_index": int(info.get("grasped_index", -1)), "target_index": target,
            "successful_taps": int(info.get("successful_taps", 0)),
            "probes": int(info.get("probes", 0)),
            "displacement": float(info.get("displacement", np.nan)), "steps": int(steps),
            "wall": wall}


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
        f"| identification (named candidate nearest the target) | {pct(col('identified'))} | - |",
        f"| grasp success when identified | {pct(col('is_success', identified))} | - |",
        f"| successful taps | {fmt_mean_se(col('successful_taps'), 1, 1)} | - |",
        f"| probes | {fmt_mean_se(col('probes'), 1, 1)} | - |",
        f"| mean displacement | {fmt_mean_se(col('displacement'), 100, 2, 'cm')} | - |",
        f"| wall time per retrieval | {fmt_mean_se(col('wall'), 1, 1, 's')} | - |",
        f"| episodes | {len(records)} | |", "",
        "Mean ± standard error over episodes. Localized and identified: localization success "
        "and the named candidate within 7.5 cm of the target's true center.",
    ]
