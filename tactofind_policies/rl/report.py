"""The benchmark table: learned vs scripted on the same seeded evaluation episodes (markdown)."""

from __future__ import annotations

import importlib.util
import json
import platform
from importlib.metadata import version
from pathlib import Path

import numpy as np

from tactofind_policies.rl.harness import learned_rows, summarize

# metric -> (column header, scale from SI, format)
COLUMNS = {
    "center_error": ("centre error (cm)", 100.0, ".1f"),
    "displacement": ("displacement (cm)", 100.0, ".2f"),
    "lift": ("lift (cm)", 100.0, ".1f"),
    "probes": ("probes", 1.0, ".1f"),
    "successful_taps": ("successful taps", 1.0, ".1f"),
    "taps": ("taps", 1.0, ".1f"),
}


def _common():
    """benchmarks/common.py (mean_se, provenance) when run from the repository, else None."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "common.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("tactofind_bench_common", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _mean_se(values) -> tuple[float, float]:
    common = _common()
    if common is not None:
        return common.mean_se(values)
    values = np.asarray(values, float)
    se = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
    return float(values.mean()), float(se)


def _fmt(values, scale=1.0, fmt=".2f", percent=False) -> str:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)] * (100.0 if percent else scale)
    if len(values) == 0:
        return "-"
    mean, se = _mean_se(values)
    unit = " %" if percent else ""
    se_txt = "" if not np.isfinite(se) else f" ± {se:{fmt}}"
    return f"{mean:{fmt}}{se_txt}{unit}"


def table_lines(results: dict) -> list[str]:
    cfg = results["config"]
    metrics = results["metrics"]
    head = ["policy", "control", "success", "return", "episode steps"]
    head += [COLUMNS[m][0] for m in metrics] + ["n"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    per_seed = learned_rows(results)
    rows = [(f"learned: {cfg['algo']} ({cfg['steps']} steps)", cfg["control"],
             list(per_seed.values()), f"{len(per_seed)} seeds x {cfg['eval_episodes']} ep")]
    scripted = results["scripted"]
    rows.append(("scripted: tactofind", "primitive",
                 [summarize([e], metrics) for e in scripted], f"{len(scripted)} ep"))
    for name, control, summaries, n in rows:
        cells = [name, control, _fmt([s["is_success"] for s in summaries], fmt=".1f", percent=True),
                 _fmt([s["return"] for s in summaries]),
                 _fmt([s["length"] for s in summaries], fmt=".1f")]
        for m in metrics:
            _, scale, fmt = COLUMNS[m]
            cells.append(_fmt([s[m] for s in summaries], scale, fmt))
        lines.append("| " + " | ".join(cells + [n]) + " |")
    return lines


def verdict(results: dict) -> str:
    per_seed = learned_rows(results)
    learned = np.mean([s["is_success"] for s in per_seed.values()])
    scripted = np.mean([e["is_success"] for e in results["scripted"]])
    ret_l = np.nanmean([s["return"] for s in per_seed.values()])
    ret_s = np.nanmean([e["return"] for e in results["scripted"]])
    if learned > scripted:
        word = "beats"
    elif learned < scripted:
        word = "does not reach"
    else:
        word = "ties"
    text = (f"**Learned {word} scripted** on success ({100 * learned:.1f} % vs {100 * scripted:.1f} %); "
            f"return {ret_l:.2f} vs {ret_s:.2f}.")
    if ret_l > ret_s and learned < scripted:
        text += (" The higher return comes without the success: the time cost of the scripted "
                 "episodes exceeds the bonus it earns, so doing little scores better on return.")
    return text


def write_report(results: dict, out_dir, command: str, png_name: str | None = None) -> Path:
    """Write ``<out_dir>/<name>.md`` (and ``<name>.json`` with the raw episodes)."""
    cfg = results["config"]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = _name(cfg)
    seeds = ", ".join(str(s) for s in cfg["seeds"])
    lines = [f"# Learned vs scripted: {cfg['task']}, {cfg['control']} control, {cfg['algo']}", "",
             verdict(results), ""] + table_lines(results) + [
        "",
        f"Learned: mean ± SE over training seeds ({seeds}) of each seed's mean over the evaluation "
        "episodes. Scripted: mean ± SE over the same episodes (the paper's policy, primitive "
        "control; a deterministic policy has no training seeds). Episode i of both is the env reset "
        f"with seed {results['scripted'][0]['seed']} + i, so both face the same scenes"
        + (" (joint-control agents: the same scenes, since the reset does not depend on the "
           "control mode)" if cfg["control"] == "joint" else "") + ".",
        f"Objects: {cfg['object_set'] or 'mesh set, ' + cfg['env_kwargs'].get('object_split', 'train')}"
        f"; env kwargs: {cfg['env_kwargs'] or 'defaults'}; max_episode_steps: "
        f"{cfg['max_episode_steps'] or 'registered'}; hyperparameters: defaults of "
        f"`tactofind_policies.rl.harness.default_hyperparams` {cfg['hyperparams'] or ''}.",
        "Training wall time per seed: "
        + ", ".join(f"{w:.0f} s" for w in results["train_wall"].values())
        + f" ({cfg['n_envs']} SubprocVecEnv workers). TensorBoard logs and final models: "
        f"`{cfg['log_dir']}/{name}_s*` (not committed).",
        "",
    ]
    if png_name:
        lines += [f"![learning curve]({png_name})", "",
                  f"Curve: deterministic evaluation every {cfg['steps'] // max(1, cfg['curve_points'])} "
                  f"steps on the first {cfg['curve_episodes']} evaluation seeds; the dashed line is the "
                  "scripted policy on those same episodes.", ""]
    lines += [_provenance(results, command)]
    path = out_dir / f"{name}.md"
    _atomic_write(path, "\n".join(lines))
    raw = {k: v for k, v in results.items() if k != "config"}
    raw["config"] = {**cfg, "seeds": list(cfg["seeds"])}
    _atomic_write(out_dir / f"{name}.json", json.dumps(raw, indent=1, default=float))
    return path


def _name(cfg: dict) -> str:
    return f"rl_{cfg['task'].split('-')[0].lower()}_{cfg['control']}_{cfg['algo']}"


def _provenance(results: dict, command: str) -> str:
    cfg = results["config"]
    seeds = f"training {list(cfg['seeds'])}; evaluation {results['scripted'][0]['seed']}.."\
            f"{results['scripted'][-1]['seed']}"
    common = _common()
    extra = ", ".join(f"{p} {version(p)}" for p in ("stable-baselines3", "sb3-contrib", "torch"))
    if common is not None:
        text = common.provenance(seeds, results["wall"])
    else:
        text = (f"- seeds: {seeds}\n- versions: Python {platform.python_version()}\n"
                f"- machine: {platform.node()}\n- wall time: {results['wall']:.0f} s\n")
    if common is not None:  # provenance names this process's argv; name the CLI call too
        text = text.replace("- command:", f"- run: `{command}` (as")
        text = text.replace("`\n- seeds", "`)\n- seeds", 1)
    return text + f"- RL stack: {extra}\n"


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
