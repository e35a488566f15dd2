"""Re-score the shipped learned agents at the checked-out commit: do their published figures hold?

A shipped agent (``tactofind_policies/agents/<task>_<control>.zip``) was evaluated when it was
trained; its ``.json`` keeps that evaluation. Its observations can change afterwards without
retraining: the Identify-v1 and Retrieve-v1 agents observe each candidate's similarity to the
target by the shipped touch encoder (``tactofind_policies.rl.features``), so new encoder weights
change what they see. This script evaluates each agent again, and the scripted policy beside
it, on the seeds of its published evaluation under physics, with the harness's own evaluation
(``tactofind_policies.rl.harness.evaluate_episodes``: the same wrappers, masks and seeds as
training's), and writes both evaluations side by side. With ``--only``, the sections of
the other agents already in OUT.json are kept (unless the agent was retrained since); each
section names the commit it was scored at.

With ``--fidelity kinematic`` both are evaluated in the kinematic twin instead, on the same
seeds: beside the physics scores this gives each agent's twin gap (what it loses when the world
it was trained in is replaced by physics). Joint-control agents have no twin.

    python benchmarks/score_shipped.py [--only identify_primitive retrieve_primitive]
    python benchmarks/score_shipped.py --fidelity kinematic --out benchmarks/results/shipped_agents_kinematic
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from tactofind.bench.provenance import RESULTS as RESULTS_DIR
from tactofind.bench.stats import table_head, table_row
from tactofind_envs.world import FIDELITIES

RESULTS = RESULTS_DIR / "shipped_agents"
SHOWN = ("is_success", "return", "length", "taps", "successful_taps", "probes", "center_error",
         "lift", "displacement")
UNITS = {"is_success": (100, "%"), "center_error": (100, "cm"), "displacement": (100, "cm"),
         "lift": (100, "cm")}


def agent_config(meta: dict, episodes: int, fidelity: str = "physics"):
    """The RLConfig an agent was trained and evaluated with (from its shipped .json), scored
    in one in-process env in the world ``fidelity``."""
    from dataclasses import fields

    from tactofind_envs.registration import task_id
    from tactofind_policies.rl.harness import RLConfig

    trained = {f.name: meta[f.name] for f in fields(RLConfig) if f.name in meta}  # ship()'s keys
    # scored in the world that ships: the current id of the task it was trained on (its
    # record keeps that id, e.g. Localize-v0)
    trained["task"] = task_id(trained["task"])
    return RLConfig(**{**trained, "eval_fidelity": fidelity}, seeds=(meta["training_seed"],),
                    eval_episodes=episodes, n_envs=1, vec_env="dummy",
                    eval_seed_base=meta["evaluation"]["seeds"][0], log_dir=None, progress=False)


def score(name: str, episodes: int | None = None, fidelity: str = "physics",
          world: dict | None = None, object_split: str | None = None) -> dict:
    """The agent ``name`` and the scripted policy on the agent's published evaluation seeds
    (the first ``episodes`` of them, default all), in the world ``fidelity``, with the world
    keywords ``world`` on top of the agent's own (e.g. the settings it was trained under), on
    the evaluation split ``object_split`` (default RLConfig.eval_object_split: novel objects,
    unless the agent's metadata names another split)."""
    from tactofind.bench.provenance import commit
    from tactofind_policies.learned import AGENTS_DIR
    from tactofind_policies.rl.harness import (
        METRICS,
        algorithm,
        evaluate_episodes,
        evaluate_scripted,
        make_vec,
        summarize,
    )

    meta = _meta(name)
    first, last = meta["evaluation"]["seeds"]
    published_n = last - first + 1
    if episodes is not None:
        last = min(last, first + episodes - 1)
    cfg = agent_config(meta, last - first + 1, fidelity)
    if world:
        cfg = dataclasses.replace(cfg, env_kwargs={**cfg.env_kwargs, **world})
    if object_split is not None:
        cfg = dataclasses.replace(cfg, eval_object_split=object_split)
    start = time.perf_counter()
    env = make_vec(cfg, fidelity=fidelity, evaluation=True)
    try:
        model = algorithm(cfg.algo).load(str(AGENTS_DIR / f"{name}.zip"), device="cpu")
        learned = evaluate_episodes(model, env, cfg.eval_episodes, cfg.algo == "maskable_ppo",
                                    cfg.eval_seed_base)
    finally:
        env.close()
    scripted = evaluate_scripted(cfg)
    keys = METRICS[cfg.task]
    return {"agent": name, "task": cfg.task, "trained_at": meta["trained_at"], "fidelity": fidelity,
            "eval_object_split": cfg.eval_object_split if cfg.object_set is None else None,
            "scored_at": commit(),
            "steps": cfg.steps, "seeds": [first, last], "wall": time.perf_counter() - start,
            "published": meta["evaluation"], "published_n": published_n,
            "now_n": len(learned),
            "now": {"learned": summarize(learned, keys), "scripted": summarize(scripted, keys)},
            "episodes": {"learned": learned, "scripted": scripted}}


def _kept_results(path: Path, names: list[str], fidelity: str) -> list[dict] | str:
    """The other agents' sections of an earlier run written to ``path``, kept when ``--only``
    re-scores some agents (each section names the commit it was scored at), or an error
    message when that run used another world. A section of an agent that has since been
    replaced (retrained: another ``trained_at``) is dropped: it scores an agent no longer
    shipped."""
    from tactofind_policies.learned import shipped_agents

    if not path.exists():
        return []
    earlier = json.loads(path.read_text())
    worlds = {r.get("fidelity", "physics") for r in earlier}
    if worlds - {fidelity}:
        return (f"--out: {path} holds scores in {sorted(worlds)}, not --fidelity {fidelity}; "
                "name another --out")
    trained_at = {name: _meta(name)["trained_at"] for name in shipped_agents()}
    return [r for r in earlier
            if r["agent"] not in names and trained_at.get(r["agent"]) == r["trained_at"]]


def _meta(name: str) -> dict:
    """A shipped agent's .json: how it was trained and how it scored."""
    from tactofind_policies.learned import AGENTS_DIR

    return json.loads((AGENTS_DIR / f"{name}.json").read_text())


def cell(summary: dict, key: str) -> str:
    value = summary.get(key)
    if value is None or not np.isfinite(value):
        return "-"
    scale, unit = UNITS.get(key, (1, ""))
    return f"{scale * value:.1f}{' ' + unit if unit else ''}" if scale != 1 else f"{value:.2f}"


def render(results: list[dict], fidelity: str = "physics") -> list[str]:
    if fidelity == "physics":
        title, intro = "# Shipped learned agents re-scored", (
            "Each shipped agent and the scripted policy, evaluated again at this commit on the "
            "seeds of the agent's published evaluation (physics, deterministic actions), beside "
            "the evaluation its `.json` published when it was trained. A change means the "
            "agent's inputs or the world changed since it was trained (for example the touch "
            "encoder whose similarity Identify-v1 and Retrieve-v1 agents observe).")
    else:
        title, intro = "# Shipped learned agents in the kinematic twin", (
            "Each shipped primitive-control agent and the scripted policy, evaluated at this "
            "commit in the kinematic twin (`fidelity=\"kinematic\"`, the world the agents were "
            "trained in) on the seeds of the agent's published evaluation (deterministic "
            "actions), beside the evaluation its `.json` published under physics. The difference "
            "between the two is the twin gap. `shipped_agents.md` scores the same agents under "
            "physics at the commit it names.")
    lines = [title, "", intro, ""]
    for r in results:
        keys = [k for k in SHOWN if k in r["now"]["learned"]]
        lines += [f"## {r['agent']}: {r['task']}, trained at {r['trained_at']} "
                  f"({r['steps']:,} steps), seeds {r['seeds'][0]}..{r['seeds'][1]}", "",
                  *table_head("policy", "evaluation", *keys)]
        now = f"now ({r['now_n']} ep)" if fidelity == "physics" else \
            f"now, kinematic ({r['now_n']} ep)"
        for policy in ("learned", "scripted"):
            for when, summary in ((f"published, physics ({r['published_n']} ep)",
                                   r["published"].get(policy, {})),
                                  (now, r["now"][policy])):
                lines.append(table_row(policy, when, *(cell(summary, k) for k in keys)))
        lines += ["", f"Scored at {r['scored_at']}; wall time: {r['wall']:.0f} s.", ""]
    return lines


def main(argv=None) -> int:
    from tactofind_policies.learned import shipped_agents

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="AGENT", help="agents (default: all)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="score only the first N published seeds (default: all of them)")
    parser.add_argument("--fidelity", choices=FIDELITIES, default="physics",
                        help="the world both policies are evaluated in (default physics)")
    parser.add_argument("--out", default=str(RESULTS), help="OUT.md and OUT.json are written")
    args = parser.parse_args(argv)
    shipped = [name for name in shipped_agents()
               if args.fidelity == "physics" or _meta(name)["control"] == "primitive"]
    names = args.only or shipped
    unknown = sorted(set(names) - set(shipped_agents()))
    if unknown:
        parser.error(f"--only: no shipped agent {unknown}; shipped: {shipped_agents()}")
    no_twin = sorted(set(names) - set(shipped))
    if no_twin:
        parser.error(f"--only: {no_twin} use joint control, which has no kinematic twin; "
                     "--fidelity kinematic scores primitive-control agents only")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")

    from tactofind.bench.provenance import provenance
    from tactofind.bench.threads import single_threaded
    from tactofind_envs.atomic import atomic_write

    single_threaded()
    start = time.perf_counter()
    out = Path(args.out)
    kept = _kept_results(out.with_suffix(".json"), names, args.fidelity) if args.only else []
    if isinstance(kept, str):
        parser.error(kept)
    fresh = {r["agent"]: r for r in kept}
    fresh.update((name, score(name, args.episodes, args.fidelity)) for name in names)
    results = [fresh[name] for name in shipped_agents() if name in fresh]
    seeds = "; ".join(f"{r['agent']}: {r['seeds'][0]}..{r['seeds'][1]}" for r in results)
    lines = render(results, args.fidelity) + provenance(seeds, time.perf_counter() - start, "1 process")
    atomic_write(out.with_suffix(".json"), json.dumps(results, indent=1, default=float) + "\n")
    atomic_write(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print(f"-> {out.with_suffix('.md')}")
    return 0

