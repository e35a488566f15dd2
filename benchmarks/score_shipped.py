"""Re-score the shipped learned agents at the checked-out commit: do their published figures hold?

A shipped agent (``tactofind_policies/agents/<task>_<control>.zip``) was evaluated when it was
trained; its ``.json`` keeps that evaluation. Its observations can change afterwards without
retraining: the Identify-v0 and Retrieve-v0 agents observe each candidate's similarity to the
target by the shipped touch encoder (``tactofind_policies.rl.features``), so new encoder weights
change what they see. This script evaluates each agent again, and the scripted policy beside
it, on the seeds of its published evaluation under physics, with the harness's own evaluation
(``tactofind_policies.rl.harness.evaluate_episodes``: the same wrappers, masks and seeds as
training's), and writes both evaluations side by side.

    python benchmarks/score_shipped.py [--only identify_primitive retrieve_primitive]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "shipped_agents"
SHOWN = ("is_success", "return", "length", "taps", "successful_taps", "probes", "center_error",
         "lift", "displacement")
UNITS = {"is_success": (100, "%"), "center_error": (100, "cm"), "displacement": (100, "cm"),
         "lift": (100, "cm")}


def agent_config(meta: dict, episodes: int):
    """The RLConfig an agent was trained and evaluated with (from its shipped .json), scored
    in one in-process env under physics."""
    from dataclasses import fields

    from tactofind_policies.rl.harness import RLConfig

    trained = {f.name: meta[f.name] for f in fields(RLConfig) if f.name in meta}  # ship()'s keys
    return RLConfig(**{**trained, "eval_fidelity": "physics"}, seeds=(meta["training_seed"],),
                    eval_episodes=episodes, n_envs=1, vec_env="dummy",
                    eval_seed_base=meta["evaluation"]["seeds"][0], log_dir=None, progress=False)


def score(name: str, episodes: int | None = None) -> dict:
    """The agent ``name`` and the scripted policy on the agent's published evaluation seeds
    (the first ``episodes`` of them, default all)."""
    from tactofind_policies.learned import AGENTS_DIR
    from tactofind_policies.rl.harness import (
        METRICS,
        algorithm,
        evaluate_episodes,
        evaluate_scripted,
        make_vec,
        summarize,
    )

    meta = json.loads((AGENTS_DIR / f"{name}.json").read_text())
    first, last = meta["evaluation"]["seeds"]
    published_n = last - first + 1
    if episodes is not None:
        last = min(last, first + episodes - 1)
    cfg = agent_config(meta, last - first + 1)
    start = time.perf_counter()
    env = make_vec(cfg, fidelity="physics")
    try:
        model = algorithm(cfg.algo).load(str(AGENTS_DIR / f"{name}.zip"), device="cpu")
        learned = evaluate_episodes(model, env, cfg.eval_episodes, cfg.algo == "maskable_ppo",
                                    cfg.eval_seed_base)
    finally:
        env.close()
    scripted = evaluate_scripted(cfg)
    keys = METRICS[cfg.task]
    return {"agent": name, "task": cfg.task, "trained_at": meta["trained_at"],
            "steps": cfg.steps, "seeds": [first, last], "wall": time.perf_counter() - start,
            "published": meta["evaluation"], "published_n": published_n,
            "now_n": len(learned),
            "now": {"learned": summarize(learned, keys), "scripted": summarize(scripted, keys)},
            "episodes": {"learned": learned, "scripted": scripted}}


def cell(summary: dict, key: str) -> str:
    value = summary.get(key)
    if value is None or not np.isfinite(value):
        return "-"
    scale, unit = UNITS.get(key, (1, ""))
    return f"{scale * value:.1f}{' ' + unit if unit else ''}" if scale != 1 else f"{value:.2f}"


def render(results: list[dict]) -> list[str]:
    lines = ["# Shipped learned agents re-scored", "",
             "Each shipped agent and the scripted policy, evaluated again at this commit on the "
             "seeds of the agent's published evaluation (physics, deterministic actions), beside "
             "the evaluation its `.json` published when it was trained. A change means the "
             "agent's inputs or the world changed since it was trained (for example the touch "
             "encoder whose similarity Identify-v0 and Retrieve-v0 agents observe).", ""]
    for r in results:
        keys = [k for k in SHOWN if k in r["now"]["learned"]]
        lines += [f"## {r['agent']}: {r['task']}, trained at {r['trained_at']} "
                  f"({r['steps']:,} steps), seeds {r['seeds'][0]}..{r['seeds'][1]}", "",
                  "| policy | evaluation | " + " | ".join(keys) + " |",
                  "|---|---|" + "---|" * len(keys)]
        for policy in ("learned", "scripted"):
            for when, summary in ((f"published ({r['published_n']} ep)",
                                   r["published"].get(policy, {})),
                                  (f"now ({r['now_n']} ep)", r["now"][policy])):
                lines.append(f"| {policy} | {when} | "
                             + " | ".join(cell(summary, k) for k in keys) + " |")
        lines += ["", f"Wall time: {r['wall']:.0f} s.", ""]
    return lines


def main(argv=None) -> int:
    from tactofind_policies.learned import shipped_agents

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="AGENT", help="agents (default: all)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="score only the first N published seeds (default: all of them)")
    parser.add_argument("--out", default=str(RESULTS), help="OUT.md and OUT.json are written")
    args = parser.parse_args(argv)
    names = args.only or shipped_agents()
    unknown = sorted(set(names) - set(shipped_agents()))
    if unknown:
        parser.error(f"--only: no shipped agent {unknown}; shipped: {shipped_agents()}")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")

    from tactofind.bench.common import provenance, single_threaded
    from tactofind_envs.atomic import atomic_write

    single_threaded()
    start = time.perf_counter()
    results = [score(name, args.episodes) for name in names]
    seeds = "; ".join(f"{r['agent']}: {r['seeds'][0]}..{r['seeds'][1]}" for r in results)
    lines = render(results) + provenance(seeds, time.perf_counter() - start, "1 process")
    out = Path(args.out)
    atomic_write(out.with_suffix(".json"), json.dumps(results, indent=1, default=float) + "\n")
    atomic_write(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print(f"-> {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
