"""Agreement of the kinematic twin with physics, scene by scene, under each scenario.

For every scene (seed) and scenario the scripted policy (``tactofind_policies.scripted_policy``)
runs Localize-v0, Identify-v0 and Retrieve-v0 once with ``fidelity="physics"`` and once with
``fidelity="kinematic"`` on the same seed (so the same scene). Compared per scene:

- occupancy: the fraction of the 81 grid cells whose ``occupied`` bit agrees at the end of
  Localize (GridProbePolicy probes every cell in both);
- taps: the distance between contact points in the (level, finger) slots that both
  fidelities filled (the scripted identification taps every candidate level by level, and the
  target's presentation), and the fraction of slots filled in one and not the other;
- success of each task both ways.

Scenes run in worker processes (concurrent.futures); a time budget stops handing out new
seeds, and only seeds finished under every scenario are reported. Each finished scene is
appended to ``OUT.partial.jsonl`` at once, and a rerun with the same options skips the scenes
recorded there (``--fresh`` starts over), so 200 scenes can be gathered over several sessions:

    python benchmarks/twin.py --scenes 200 --workers 2 --budget-minutes 24
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
TASKS = ("TactoFind/Localize-v0", "TactoFind/Identify-v0", "TactoFind/Retrieve-v0")
FIDELITIES = ("physics", "kinematic")
_ENVS: dict = {}


def scenario_supported() -> bool:
    from tactofind_envs.base_env import TactoFindEnv

    return "scenario" in inspect.signature(TactoFindEnv.__init__).parameters


def _env(task: str, fidelity: str, scenario: str, object_set):
    key = (task, fidelity, scenario, object_set)
    if key not in _ENVS:
        import gymnasium as gym

        kwargs = {"fidelity": fidelity}
        if object_set is not None:
            kwargs["object_set"] = object_set
        if scenario_supported():
            kwargs["scenario"] = scenario
        _ENVS[key] = gym.make(task, **kwargs)
    return _ENVS[key]


def _episode(task: str, fidelity: str, scenario: str, seed: int, object_set) -> dict:
    from tactofind_policies import scripted_policy

    env = _env(task, fidelity, scenario, object_set)
    policy = scripted_policy(env)
    start = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    steps = 0
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    out = {"is_success": bool(info.get("is_success", False)), "steps": steps,
           "wall": time.perf_counter() - start}
    for key in ("identified", "localized", "grasped_index", "target_index", "declared"):
        if key in info:
            out[key] = info[key]
    for key in ("occupied", "contact_height", "target_mask", "target_points",
                "candidate_mask", "candidate_points"):
        if key in obs:
            out[key] = np.asarray(obs[key], float)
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


def run_scene(seed: int, scenario: str, object_set) -> dict:
    """Every task both ways on one seed; the per-scene record (``error`` set when an
    episode raised: the scene is then left out of the table and counted)."""
    try:
        return _run_scene(seed, scenario, object_set)
    except Exception as error:  # noqa: BLE001 - one scene's failure must not end the run
        return {"seed": seed, "scenario": scenario, "scenario_applied": scenario_supported(),
                "error": f"{type(error).__name__}: {error}"}


def _run_scene(seed: int, scenario: str, object_set) -> dict:
    os.environ.setdefault("MUJOCO_GL", "egl")
    record: dict = {"seed": seed, "scenario": scenario,
                    "scenario_applied": scenario_supported()}
    runs = {}
    for task in TASKS:
        name = task.split("/")[1].split("-")[0].lower()
        for fidelity in FIDELITIES:
            runs[(name, fidelity)] = result = _episode(task, fidelity, scenario, seed, object_set)
            record[f"{name}_{fidelity}_success"] = result["is_success"]
            record[f"{name}_{fidelity}_wall"] = result["wall"]
            record[f"{name}_{fidelity}_steps"] = result["steps"]
            for key in ("identified", "localized", "grasped_index", "target_index", "declared"):
                if key in result:
                    record[f"{name}_{fidelity}_{key}"] = result[key]
    occ_p = runs[("localize", "physics")]["occupied"] > 0.5
    occ_k = runs[("localize", "kinematic")]["occupied"] > 0.5
    record["cells_agree"] = float(np.mean(occ_p == occ_k))
    record["cells_physics_only"] = int(np.sum(occ_p & ~occ_k))
    record["cells_kinematic_only"] = int(np.sum(occ_k & ~occ_p))
    record["occupied_physics"] = occ_p.astype(int).tolist()
    record["occupied_kinematic"] = occ_k.astype(int).tolist()
    record.update(_tap_agreement(runs[("identify", "physics")], runs[("identify", "kinematic")]))
    return record


def _init_worker() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _fmt(values, scale=1.0, digits=1) -> str:
    values = np.asarray([v for v in values if np.isfinite(v)], float) * scale
    if len(values) == 0:
        return "-"
    se = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
    mean = f"{values.mean():.{digits}f}"
    return f"{mean} ± {se:.{digits}f}" if np.isfinite(se) else mean


def render(records: list[dict], scenarios, seeds: list[int], provenance: list[str],
           requested: int, scenario_applied: bool) -> list[str]:
    lines = ["# Kinematic twin vs physics: agreement on the same scenes", "",
             f"{len(seeds)} scenes per scenario (of {requested} requested; seeds "
             f"{seeds[0] if seeds else '-'}..{seeds[-1] if seeds else '-'}, the same seeds in "
             "every row), scripted policies, object set: the committed mesh `train` split.", ""]
    if not scenario_applied:
        lines += ["**The env has no `scenario` keyword at this commit: every row ran with the "
                  "env's defaults.**", ""]
    lines += ["| scenario | scenes | occupancy cells agreeing (%) | scenes ≥ 95 % cells | "
              "tap contact-point distance, mean (mm) | median (mm) | matched slots within 2 mm "
              "(%) | tap slots in one only (%) |",
              "|---|---|---|---|---|---|---|---|"]
    for sc in scenarios:
        rows = [r for r in records if r["scenario"] == sc]
        if not rows:
            continue
        cells = [r["cells_agree"] for r in rows]
        one = sum(r["tap_slots_one_only"] for r in rows)
        close = sum(r["tap_slots_within_2mm"] for r in rows)
        matched = sum(r["tap_slots_matched"] for r in rows)
        anyslot = sum(r["tap_slots_any"] for r in rows)
        lines.append(
            f"| {sc} | {len(rows)} | {_fmt(cells, 100)} | "
            f"{100 * np.mean(np.array(cells) >= 0.95):.0f} % | "
            f"{_fmt([r['tap_distance_mean'] for r in rows], 1000, 2)} | "
            f"{1000 * np.nanmedian([r['tap_distance_median'] for r in rows]):.2f} | "
            f"{100 * close / max(matched, 1):.1f} | {100 * one / max(anyslot, 1):.1f} |")
    lines += ["", "Scripted success both ways (% of scenes; *agree*: both succeeded or both failed):",
              "", "| scenario | task | physics | kinematic | agree | physics s/episode | "
              "kinematic s/episode |", "|---|---|---|---|---|---|---|"]
    for sc in scenarios:
        rows = [r for r in records if r["scenario"] == sc]
        for task in ("localize", "identify", "retrieve"):
            if not rows:
                continue
            p = np.array([r[f"{task}_physics_success"] for r in rows])
            k = np.array([r[f"{task}_kinematic_success"] for r in rows])
            wp = np.median([r[f"{task}_physics_wall"] for r in rows])
            wk = np.median([r[f"{task}_kinematic_wall"] for r in rows])
            lines.append(f"| {sc} | {task} | {100 * p.mean():.1f} | {100 * k.mean():.1f} | "
                         f"{100 * np.mean(p == k):.1f} | {wp:.2f} | {wk:.3f} |")
    lines += ["", "The grasp rule alone: Retrieve scenes where both fidelities grasped the true "
              "target's candidate (`identified`), and how often each lifted it:", "",
              "| scenario | scenes | physics lifted (%) | kinematic lifted (%) | agree (%) |",
              "|---|---|---|---|---|"]
    for sc in scenarios:
        rows = [r for r in records if r["scenario"] == sc
                and r.get("retrieve_physics_identified") and r.get("retrieve_kinematic_identified")]
        if rows:
            p = np.array([r["retrieve_physics_success"] for r in rows])
            k = np.array([r["retrieve_kinematic_success"] for r in rows])
            lines.append(f"| {sc} | {len(rows)} | {100 * p.mean():.1f} | {100 * k.mean():.1f} | "
                         f"{100 * np.mean(p == k):.1f} |")
    lines += ["", "Cells: the occupied bit of every cell of the 9 x 9 grid after probing all of "
              "them. Tap distance: per scene the mean distance between the contact points of the "
              "(level, finger) slots both fidelities filled (target presentation and every "
              "candidate), then mean ± SE over scenes; median: the median over scenes of each "
              "scene's median; within 2 mm: pooled over every matched slot. Slots in one only: "
              "filled by one fidelity and not the other (a tap that touched in one world only). "
              "Seconds per episode are medians and "
              "include the reset. The twin's grasp rule is in "
              "`tactofind_envs.world.kinematic.KinematicWorld`; Retrieve's success both ways "
              "measures it.", "", *provenance]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200)
    parser.add_argument("--seed-start", type=int, default=1_000_000)
    parser.add_argument("--scenarios", nargs="+", default=["paper", "ideal"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--budget-minutes", type=float, default=24.0,
                        help="stop handing out new seeds after this long")
    parser.add_argument("--object-set", default=None)
    parser.add_argument("--out", default=str(RESULTS / "twin"))
    parser.add_argument("--render-only", action="store_true",
                        help="rewrite OUT.md from the records in OUT.json (no runs)")
    parser.add_argument("--fresh", action="store_true",
                        help="discard the scenes recorded in OUT.partial.jsonl")
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tactofind.bench.provenance import commit, provenance
    from tactofind.bench.records import plain
    from tactofind_envs.atomic import atomic_write

    out = Path(args.out)
    if args.render_only:
        saved = json.loads(out.with_suffix(".json").read_text())
        _write_table(out, saved["records"], saved["scenarios"], saved["seeds"],
                     saved["provenance"], saved["requested"], saved["scenario_applied"],
                     saved["failed"])
        return
    start = time.perf_counter()
    partial = out.with_suffix(".partial.jsonl")
    measured_at = commit()
    records = load_partial(partial, args.object_set, fresh=args.fresh)
    have = {(r["seed"], r["scenario"]) for r in records}
    requested = [(args.seed_start + i, sc) for i in range(args.scenes) for sc in args.scenarios]
    jobs = [job for job in requested if job not in have]
    print(f"{len(have)} scene runs already recorded in {partial}; {len(jobs)} to run", flush=True)
    with ProcessPoolExecutor(args.workers, initializer=_init_worker) as pool:
        pending, queue = set(), list(jobs)
        while queue or pending:
            while queue and len(pending) < args.workers and \
                    time.perf_counter() - start < 60 * args.budget_minutes:
                seed, sc = queue.pop(0)
                pending.add(pool.submit(run_scene, seed, sc, args.object_set))
            if not pending:
                break
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                r = {**future.result(), "commit": measured_at}
                records.append(r)
                append_partial(partial, r, args.object_set)
                if "error" in r:
                    print(f"{r['seed']} {r['scenario']}: {r['error']}", flush=True)
                    continue
                print(f"{r['seed']} {r['scenario']}: cells {100 * r['cells_agree']:.1f} %, "
                      f"taps {1000 * r['tap_distance_mean']:.2f} mm, "
                      f"{time.perf_counter() - start:.0f} s", flush=True)
            if time.perf_counter() - start >= 60 * args.budget_minutes:
                queue.clear()
    failed = [r for r in records if "error" in r]
    wanted = set(requested)
    records = [r for r in records if "error" not in r and (r["seed"], r["scenario"]) in wanted]
    by_seed: dict[int, set] = {}
    for r in records:
        by_seed.setdefault(r["seed"], set()).add(r["scenario"])
    seeds = sorted(s for s, scs in by_seed.items() if scs >= set(args.scenarios))
    kept = sorted((r for r in records if r["seed"] in seeds),
                  key=lambda r: (r["scenario"], r["seed"]))
    applied = bool(kept) and all(r["scenario_applied"] for r in kept)
    wall = time.perf_counter() - start
    prov = provenance(f"{seeds[0] if seeds else '-'}..{seeds[-1] if seeds else '-'} "
                      f"({len(seeds)} complete of {args.scenes} requested)", wall,
                      f"{args.workers} processes (concurrent.futures)")
    measured = sorted({r.get("commit", "unknown") for r in kept})
    prov.append(f"- scenes measured at: {', '.join(measured) or '-'} (resumed runs keep each "
                "scene's commit)")
    atomic_write(out.with_suffix(".json"), json.dumps(plain({
        "command": sys.argv, "scenarios": args.scenarios, "seeds": seeds, "requested": args.scenes,
        "scenario_applied": applied, "provenance": prov, "records": kept, "failed": failed}),
        indent=1) + "\n")
    _write_table(out, kept, args.scenarios, seeds, prov, args.scenes, applied, failed)


def load_partial(path: Path, object_set, fresh: bool = False) -> list[dict]:
    """The scene records of earlier runs with this object set (failed runs are retried)."""
    if fresh and path.exists():
        path.unlink()
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:  # a line cut by a kill mid-write
            continue
        if entry.get("object_set") == object_set and "error" not in entry["record"]:
            records.append(entry["record"])
    return records


def append_partial(path: Path, record: dict, object_set) -> None:
    """Append one scene record (it names the commit that measured it)."""
    from tactofind.bench.records import plain

    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:
        f.write(json.dumps(plain({"object_set": object_set, "record": record})) + "\n")


def _write_table(out: Path, kept, scenarios, seeds, prov, requested, applied, failed) -> None:
    from tactofind_envs.atomic import atomic_write

    lines = render(kept, scenarios, seeds, prov, requested, applied)
    if failed:
        lines.insert(4, f"{len(failed)} scene runs raised and are left out: "
                     + "; ".join(f"{r['seed']} {r['scenario']}: {r['error'][:120]}"
                                 for r in failed[:5]) + "\n")
    atomic_write(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
