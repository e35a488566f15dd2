"""Agreement of the kinematic twin with physics, scene by scene, under each scenario.

For every scene (seed) and scenario (a row) the scripted policy
(``tactofind_policies.scripted_policy``) runs Localize-v1, Identify-v1 and Retrieve-v1 once in
each fidelity (``tactofind_envs.world.FIDELITIES``) on the same seed, so the same scene.
Compared per scene:

- occupancy: the fraction of the 81 grid cells whose ``occupied`` bit agrees at the end of
  Localize (GridProbePolicy probes every cell in both);
- taps: the distance between contact points in the (level, finger) slots that both
  fidelities filled (the scripted identification taps every candidate level by level, and the
  target's presentation), and the fraction of slots filled in one and not the other;
- success of each task both ways.

A table of the bench layer (``tactofind.bench.runner``): ``tactofind bench tables --only twin``
keeps the scene records in ``twin.json`` and resumes from them; only seeds finished under every
scenario are reported.
"""

from __future__ import annotations

import inspect
import os
import time

import numpy as np

from tactofind.bench.runner import select_rows
from tactofind.bench.stats import fmt_mean_se, fmt_rate, markdown_table
from tactofind.bench.threads import single_threaded
from tactofind_envs.world import FIDELITIES
from tactofind_envs.world.scenarios import SCENARIO_ALIASES, SCENARIOS

NAME = "twin"
TASKS = ("TactoFind/Localize-v1", "TactoFind/Identify-v1", "TactoFind/Retrieve-v1")
CONFIG = {"envs": TASKS, "fidelities": FIDELITIES}
# a row per scenario; "paper", the default scenario's old name, names the rows recorded under it
ROWS = (*SCENARIO_ALIASES, *SCENARIOS)
DEFAULT_ROWS = ("paper", "ideal")
INFO_KEYS = ("identified", "localized", "grasped_index", "target_index", "declared")
OBS_KEYS = ("occupied", "contact_height", "target_mask", "target_points", "candidate_mask",
            "candidate_points")
_ENVS: dict = {}  # one env per (task, fidelity, scenario, object set) and worker process


def units(scenes: int, seed_start: int, rows: tuple | None = None,
          object_set: str | None = None) -> list[dict]:
    """Scenarios interleaved seed by seed (default: paper and ideal), so a partial run covers
    every scenario; ``object_set`` (default: the mesh set's ``train`` split) as the env's."""
    return [{"row": row, "seed": seed, "object_set": object_set}
            for seed in range(seed_start, seed_start + scenes)
            for row in select_rows(ROWS, rows or DEFAULT_ROWS)]


def scenario_supported() -> bool:
    from tactofind_envs.base_env import TactoFindEnv

    return "scenario" in inspect.signature(TactoFindEnv.__init__).parameters


def _env(task: str, fidelity: str, scenario: str, object_set):
    key = (task, fidelity, scenario, object_set)
    if key not in _ENVS:
        import gymnasium as gym

        import tactofind_envs  # noqa: F401  (registers the ids in a fresh worker)

        kwargs = {"fidelity": fidelity}
        if object_set is not None:
            kwargs["object_set"] = object_set
        if scenario_supported():
            kwargs["scenario"] = scenario
        _ENVS[key] = gym.make(task, **kwargs)
    return _ENVS[key]


def _episode(task: str, fidelity: str, scenario: str, seed: int, object_set) -> dict:
    from tactofind_policies import scripted_policy
    from tactofind_policies.base import run_episode

    env = _env(task, fidelity, scenario, object_set)
    policy = scripted_policy(env)
    start = time.perf_counter()
    info, steps, obs = run_episode(env, policy, seed, final_obs=True)
    out = {"is_success": bool(info.get("is_success", False)), "steps": steps,
           "wall": time.perf_counter() - start}
    out.update((key, info[key]) for key in INFO_KEYS if key in info)
    out.update((key, np.asarray(obs[key], float)) for key in OBS_KEYS if key in obs)
    return out


def _tap_agreement(a: dict, b: dict) -> dict:
    distances, filled_one, filled_any = [], 0, 0
    for prefix in ("target", "candidate"):
        ma, mb = a[f"{prefix}_mask"] > 0.5, b[f"{prefix}_mask"] > 0.5
        pa = a[f"{prefix}_points"].reshape(-1, 3)
        pb = b[f"{prefix}_points"].reshape(-1, 3)
        both = ma & mb
        distances += np.linalg.norm(pa[both] - pb[both], axis=1).tolist()
        filled_one += int(np.sum(ma ^ mb))
        filled_any += int(np.sum(ma | mb))
    return {"tap_distance_mean": float(np.mean(distances)) if distances else float("nan"),
            "tap_distance_median": float(np.median(distances)) if distances else float("nan"),
            "tap_slots_matched": len(distances), "tap_slots_one_only": filled_one,
            "tap_slots_within_2mm": int(np.sum(np.asarray(distances) <= 0.002)),
            "tap_slots_any": filled_any}


def run_unit(unit: dict) -> dict:
    """Every task in both fidelities on one seed under one scenario: the scene's record."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    single_threaded()
    seed, scenario, object_set = unit["seed"], unit["row"], unit.get("object_set")
    record: dict = {"row": scenario, "seed": seed, "scenario": scenario,
                    "scenario_applied": scenario_supported()}
    runs = {}
    for task in TASKS:
        name = task.split("/")[1].split("-")[0].lower()
        for fidelity in FIDELITIES:
            runs[(name, fidelity)] = result = _episode(task, fidelity, scenario, seed, object_set)
            record[f"{name}_{fidelity}_success"] = result["is_success"]
            record[f"{name}_{fidelity}_wall"] = result["wall"]
            record[f"{name}_{fidelity}_steps"] = result["steps"]
            record.update((f"{name}_{fidelity}_{key}", result[key])
                          for key in INFO_KEYS if key in result)
    occ_p = runs[("localize", "physics")]["occupied"] > 0.5
    occ_k = runs[("localize", "kinematic")]["occupied"] > 0.5
    record["cells_agree"] = float(np.mean(occ_p == occ_k))
    record["cells_physics_only"] = int(np.sum(occ_p & ~occ_k))
    record["cells_kinematic_only"] = int(np.sum(occ_k & ~occ_p))
    record["occupied_physics"] = occ_p.astype(int).tolist()
    record["occupied_kinematic"] = occ_k.astype(int).tolist()
    record.update(_tap_agreement(runs[("identify", "physics")], runs[("identify", "kinematic")]))
    return record


def complete(records: list[dict], scenarios) -> tuple[list[dict], list[int]]:
    """The records of the seeds finished under every scenario, by (scenario, seed), and those
    seeds."""
    by_seed: dict[int, set] = {}
    for r in records:
        by_seed.setdefault(r["seed"], set()).add(r["row"])
    seeds = sorted(s for s, rows in by_seed.items() if rows >= set(scenarios))
    kept = sorted((r for r in records if r["seed"] in seeds and r["row"] in scenarios),
                  key=lambda r: (ROWS.index(r["row"]), r["seed"]))
    return kept, seeds


def render(records: list[dict], units_: list[dict]) -> list[str]:
    scenarios = [row for row in ROWS if any(u["row"] == row for u in (units_ or records))]
    requested = len({u["seed"] for u in units_}) if units_ else None
    records, seeds = complete(records, scenarios)
    if requested is None:
        requested = len(seeds)
    scenario_applied = bool(records) and all(r["scenario_applied"] for r in records)
    lines = ["# Kinematic twin vs physics: agreement on the same scenes", "",
             f"{len(seeds)} scenes per scenario (of {requested} requested; seeds "
             f"{seeds[0] if seeds else '-'}..{seeds[-1] if seeds else '-'}, the same seeds in "
             "every row), scripted policies, object set: the committed mesh `train` split.", ""]
    if not scenario_applied:
        lines += ["**The env has no `scenario` keyword at this commit: every row ran with the "
                  "env's defaults.**", ""]
    rows = []
    for sc in scenarios:
        got = [r for r in records if r["row"] == sc]
        if not got:
            continue
        cells = [r["cells_agree"] for r in got]
        one = sum(r["tap_slots_one_only"] for r in got)
        close = sum(r["tap_slots_within_2mm"] for r in got)
        matched = sum(r["tap_slots_matched"] for r in got)
        anyslot = sum(r["tap_slots_any"] for r in got)
        rows.append((sc, len(got), fmt_mean_se(cells, 100),
                     f"{100 * np.mean(np.array(cells) >= 0.95):.0f} %",
                     fmt_mean_se([r["tap_distance_mean"] for r in got], 1000, 2),
                     f"{1000 * np.nanmedian([r['tap_distance_median'] for r in got]):.2f}",
                     f"{100 * close / max(matched, 1):.1f}", f"{100 * one / max(anyslot, 1):.1f}"))
    lines += markdown_table(("scenario", "scenes", "occupancy cells agreeing (%)",
                             "scenes ≥ 95 % cells", "tap contact-point distance, mean (mm)",
                             "median (mm)", "matched slots within 2 mm (%)",
                             "tap slots in one only (%)"), rows)
    rows = []
    for sc in scenarios:
        got = [r for r in records if r["row"] == sc]
        for task in ("localize", "identify", "retrieve"):
            if not got:
                continue
            p = np.array([r[f"{task}_physics_success"] for r in got])
            k = np.array([r[f"{task}_kinematic_success"] for r in got])
            wp = np.median([r[f"{task}_physics_wall"] for r in got])
            wk = np.median([r[f"{task}_kinematic_wall"] for r in got])
            rows.append((sc, task, fmt_rate(list(p)), fmt_rate(list(k)),
                         f"{100 * np.mean(p == k):.1f}", f"{wp:.2f}", f"{wk:.3f}"))
    lines += ["", "Scripted success both ways (% of scenes, 95 % Wilson intervals; *agree*: both succeeded or both failed):",
              "", *markdown_table(("scenario", "task", "physics", "kinematic", "agree",
                                   "physics s/episode", "kinematic s/episode"), rows)]
    rows = []
    for sc in scenarios:
        got = [r for r in records if r["row"] == sc
               and r.get("retrieve_physics_identified") and r.get("retrieve_kinematic_identified")]
        if got:
            p = np.array([r["retrieve_physics_success"] for r in got])
            k = np.array([r["retrieve_kinematic_success"] for r in got])
            rows.append((sc, len(got), fmt_rate(list(p)), fmt_rate(list(k)),
                         f"{100 * np.mean(p == k):.1f}"))
    lines += ["", "The grasp rule alone: Retrieve scenes where both fidelities grasped the true "
              "target's candidate (`identified`), and how often each lifted it:", "",
              *markdown_table(("scenario", "scenes", "physics lifted (%)", "kinematic lifted (%)",
                               "agree (%)"), rows)]
    lines += ["", "Cells: the occupied bit of every cell of the 9 x 9 grid after probing all of "
              "them. Tap distance: per scene the mean distance between the contact points of the "
              "(level, finger) slots both fidelities filled (target presentation and every "
              "candidate), then mean ± 95 % t half-width over scenes; median: the median over scenes of each "
              "scene's median; within 2 mm: pooled over every matched slot. Slots in one only: "
              "filled by one fidelity and not the other (a tap that touched in one world only). "
              "Seconds per episode are medians and "
              "include the reset. The twin's grasp rule is in "
              "`tactofind_envs.world.kinematic.KinematicWorld`; Retrieve's success both ways "
              "measures it."]
    return lines
