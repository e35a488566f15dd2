"""The `tactofind bench rl` report: learned vs scripted on the same seeded evaluation episodes.

Written from the results of ``tactofind_policies.rl.train_and_evaluate``: a Markdown table, the
raw episodes as JSON beside it, and the provenance lines of ``tactofind.bench.provenance``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tactofind.bench.stats import fmt_rate, t_half_width, table_head, table_row, wilson
from tactofind_envs.atomic import atomic_write
from tactofind_policies.rl.harness import learned_rows, summarize

MIN_VERDICT_EPISODES = 20  # per policy: with fewer, the report draws no verdict
# metric -> (column header, scale from SI, format)
COLUMNS = {
    "center_error": ("centre error (cm)", 100.0, ".1f"),
    "displacement": ("displacement (cm)", 100.0, ".2f"),
    "lift": ("lift (cm)", 100.0, ".1f"),
    "probes": ("probes", 1.0, ".1f"),
    "successful_taps": ("successful taps", 1.0, ".1f"),
    "taps": ("taps", 1.0, ".1f"),
}


def _fmt(values, scale=1.0, fmt=".2f", percent=False) -> str:
    """Mean ± the half-width of its 95 % t interval (none from one value or identical ones)."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)] * (100.0 if percent else scale)
    if len(values) == 0:
        return "-"
    mean, half = float(values.mean()), t_half_width(values)
    unit = " %" if percent else ""
    half_txt = "" if not np.isfinite(half) or half == 0 else f" ± {half:{fmt}}"  # never "± 0.0"
    return f"{mean:{fmt}}{half_txt}{unit}"


def table_lines(results: dict) -> list[str]:
    cfg = results["config"]
    metrics = results["metrics"]
    head = ["policy", "control", "success", "return", "episode steps"]
    head += [COLUMNS[m][0] for m in metrics] + ["n"]
    lines = table_head(*head)
    per_seed = learned_rows(results)
    learned = [e for eps in results["learned"].values() for e in eps]
    rows = [(f"learned: {cfg['algo']} ({cfg['steps']} steps)", cfg["control"],
             list(per_seed.values()), f"{len(per_seed)} seeds x {cfg['eval_episodes']} ep",
             learned)]
    scripted = results["scripted"]
    rows.append(("scripted: tactofind", "primitive",
                 [summarize([e], metrics) for e in scripted], f"{len(scripted)} ep", scripted))
    joint = results.get("scripted_joint")
    if joint:  # the same grasp as setpoint deltas: the warm start's teacher
        rows.append(("scripted: tactofind, as setpoint deltas", "joint",
                     [summarize([e], metrics) for e in joint], f"{len(joint)} ep", joint))
    for name, control, summaries, n, episodes in rows:
        # success: the pooled episodes' rate with its Wilson interval
        cells = [name, control, fmt_rate([bool(e["is_success"]) for e in episodes]),
                 _fmt([s["return"] for s in summaries]),
                 _fmt([s["length"] for s in summaries], fmt=".1f")]
        for m in metrics:
            _, scale, fmt = COLUMNS[m]
            cells.append(_fmt([s[m] for s in summaries], scale, fmt))
        lines.append(table_row(*cells, n))
    return lines


def verdict(results: dict) -> str:
    """Learned vs scripted on success, only as far as the episodes support it: none from fewer
    than ``MIN_VERDICT_EPISODES`` episodes of either policy; "beats" or "does not reach" only
    where the two rates' Wilson 95 % intervals are apart."""
    learned = [bool(e["is_success"]) for eps in results["learned"].values() for e in eps]
    scripted = [bool(e["is_success"]) for e in results["scripted"]]
    per_seed = learned_rows(results)
    ret_l = np.nanmean([s["return"] for s in per_seed.values()])
    ret_s = np.nanmean([e["return"] for e in results["scripted"]])
    rates = (f"success {100 * np.mean(learned):.1f} % vs {100 * np.mean(scripted):.1f} % "
             f"({len(learned)} learned and {len(scripted)} scripted episodes); "
             f"return {ret_l:.2f} vs {ret_s:.2f}.")
    if min(len(learned), len(scripted)) < MIN_VERDICT_EPISODES:
        return (f"**Too few episodes for a verdict** (a verdict needs at least "
                f"{MIN_VERDICT_EPISODES} evaluation episodes of each policy): {rates}")
    low_l, high_l = wilson(sum(learned), len(learned))
    low_s, high_s = wilson(sum(scripted), len(scripted))
    if low_l > high_s:
        word = "Learned beats scripted"
    elif high_l < low_s:
        word = "Learned does not reach scripted"
    else:
        word = "Learned and scripted are not told apart"
    return (f"**{word}** on success (Wilson 95 % intervals {100 * low_l:.0f}-{100 * high_l:.0f} % "
            f"and {100 * low_s:.0f}-{100 * high_s:.0f} %): {rates}")


def write_report(results: dict, out_dir, provenance_lines: list[str],
                 png_name: str | None = None) -> Path:
    """Write ``<out_dir>/<name>.md`` (and ``<name>.json`` with the raw episodes); the
    provenance lines (``tactofind.bench.cli.rl_provenance``) end the page. The learning curve
    ``png_name`` is shown only where curve points were measured."""
    cfg = results["config"]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = _name(cfg)
    seeds = ", ".join(str(s) for s in cfg["seeds"])
    lines = [f"# Learned vs scripted: {cfg['task']}, {cfg['control']} control, {cfg['algo']}", "",
             verdict(results), ""] + table_lines(results) + [
        "",
        "Success: the rate over every evaluation episode with its 95 % Wilson interval. Other "
        f"columns: learned, mean ± the half-width of its 95 % t interval over training seeds "
        f"({seeds}) of each seed's mean over the evaluation episodes; scripted, the same over "
        "the episodes (the paper's policy, primitive "
        "control; a deterministic policy has no training seeds). Episode i of both is the env reset "
        f"with seed {results['scripted'][0]['seed']} + i, so both face the same scenes"
        + (" (joint-control agents: the same scenes, since the reset does not depend on the "
           "control mode)" if cfg["control"] == "joint" else "") + ".",
        "Objects: " + (cfg["object_set"] or "mesh set, trained on "
                       + cfg["env_kwargs"].get("object_split", "train") + ", evaluated on "
                       + cfg.get("eval_object_split", cfg["env_kwargs"].get("object_split",
                                                                            "train")))
        + f"; env kwargs: {cfg['env_kwargs'] or 'defaults'}; max_episode_steps: "
        f"{cfg['max_episode_steps'] or 'registered'}; hyperparameters: defaults of "
        f"`tactofind_policies.rl.harness.default_hyperparams` {cfg['hyperparams'] or ''}"
        f"; touch-similarity feature: {cfg.get('similarity', 'histogram')}"
        + ("; agent actions: candidate-level (`tactofind_policies.rl.candidate_tapping`: the "
           "agent picks the candidate to tap and when to declare, the paper's rule the level; "
           "its episode steps count its choices, taps count the env's taps)"
           if cfg.get("actions", "env") == "candidate" else "")
        + (f"; warm start: behaviour cloning of the scripted method on {cfg['warm_start']} "
           "demonstration episodes (`tactofind_policies.rl.warm_start`, seeds from 500,000), "
           "then RL" if cfg.get("warm_start") else "")
        + (f", the cloning kept during RL at weight {cfg['keep_clone']} halving every 200k "
           "steps" if cfg.get("keep_clone") else "") + ".",
        "Wall time per seed, training" + (" with its curve points" if has_curve(results) else "")
        + " and the final evaluation: "
        + ", ".join(f"{w:.0f} s" for w in results["train_wall"].values())
        + f" ({vec_text(cfg)}). " + _logs_text(cfg, name),
        "",
    ]
    if png_name and has_curve(results):
        lines += [f"![learning curve]({png_name})", "",
                  f"Curve: deterministic evaluation every {cfg['steps'] // max(1, cfg['curve_points'])} "
                  f"steps on the first {cfg['curve_episodes']} evaluation seeds; the dashed line is the "
                  "scripted policy on those same episodes.", ""]
    lines += list(provenance_lines)
    path = out_dir / f"{name}.md"
    atomic_write(path, "\n".join(lines) + "\n")
    raw = {k: v for k, v in results.items() if k != "config"}
    raw["config"] = {**cfg, "seeds": list(cfg["seeds"])}
    atomic_write(out_dir / f"{name}.json", json.dumps(raw, indent=1, default=float) + "\n")
    return path


def has_curve(results: dict) -> bool:
    """Were curve points measured (``curve_points`` > 0 and a point recorded)?"""
    return results["config"]["curve_points"] > 0 and any(results["curves"].values())


def _logs_text(cfg: dict, name: str) -> str:
    """Where the TensorBoard logs and final models went, or that none were kept."""
    log_dir = cfg["log_dir"]
    if not log_dir:
        return "No TensorBoard logs or final models were kept (`--log-dir ''`)."
    return (f"TensorBoard logs: `{log_dir}/{name}_s*`; final models: "
            f"`{log_dir}/checkpoints/{name}_s*/checkpoint.zip` (not committed; "
            "`tactofind_policies.learned.ship_agent` ships one).")


def vec_text(cfg: dict) -> str:
    """How a seed's training envs ran, in words."""
    if cfg["n_envs"] == 1 or cfg.get("vec_env") == "dummy":
        return f"{cfg['n_envs']} env(s) in the training process, DummyVecEnv"
    return f"{cfg['n_envs']} SubprocVecEnv workers"


def _name(cfg: dict) -> str:
    return f"rl_{cfg['task'].split('-')[0].lower()}_{cfg['control']}_{cfg['algo']}"
