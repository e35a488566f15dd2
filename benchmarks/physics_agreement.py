"""Does a speed lever keep the physics? Scripted episodes with a world keyword on and off, paired.

Runs the paper's scripted policy on the same development scenes (seeds below 1,000,000) once
per value of one world keyword, one value per process, and appends one JSON line per episode
to ``--records`` (a stopped run resumes). ``--summarise`` writes the paired comparison: success
rates and their paired difference (within 2 standard errors passes), mean displacement and
center error (within 10 % passes), the share of scenes whose every probe and tap result is
the same, and where the others part.

    python benchmarks/physics_agreement.py --keyword island_sleep --value false --scenes 30 &
    python benchmarks/physics_agreement.py --keyword island_sleep --value true --scenes 30
    python benchmarks/physics_agreement.py --keyword island_sleep --summarise

A control for the scenes that differ: ``--nudge 1e-11 --value false`` replays only those
scenes with the baseline value and the hand (its mount and setpoint) moved up ``--nudge``
metres after reset (as far as a free-air jump's rounding moves it); a scene that parts from
the baseline under that nudge as well is chaotic at that scale, which the summary names as
its cause.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
# (row, task id, env keywords, the info key of the row's error figure or None). The labels
# are the keys of development records measured at -v0 (benchmarks/results/agreement_*): kept.
# Those Identify and Grasp records predate candidate_start="localization" (issue 40), so their
# rows pin the start they measured ("noise"); the "-v1" rows measure today's default start.
ROWS = (
    ("Localize-v0, 1 object", "TactoFind/Localize-v1", {"num_objects": 1}, "center_error"),
    ("Localize-v0, 3 objects", "TactoFind/Localize-v1", {}, "center_error"),
    ("Identify-v0", "TactoFind/Identify-v1", {"candidate_start": "noise"}, None),
    ("Identify-v1, localization start", "TactoFind/Identify-v1", {}, None),
    ("Grasp-v0", "TactoFind/Grasp-v1", {"candidate_start": "noise"}, None),
    ("Grasp-v1, localization start", "TactoFind/Grasp-v1", {}, None),
    ("Retrieve-v0", "TactoFind/Retrieve-v1", {}, None),
)
ROW_NAMES = tuple(row for row, *_ in ROWS)
SEED_START = 2_000  # development seeds


def _value(text: str):
    named = {"true": True, "false": False, "none": None}
    if text.lower() in named:
        return named[text.lower()]
    try:
        return float(text)
    except ValueError:
        return text


def episode(task: str, keywords: dict, seed: int, error_key: str | None,
            nudge: float = 0.0) -> dict:
    """One scripted episode, with its trace: per step the action and the contacts it reported
    (every probe's and tap's result), and the objects' largest displacement so far (ground
    truth, to name the cause where two traces part)."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401
    from tactofind_envs.world.controllers import PhysicsError
    from tactofind_policies import scripted_policy

    env = gym.make(task, **keywords)
    policy = scripted_policy(env)
    world = env.unwrapped.world
    start = time.perf_counter()
    obs, info = env.reset(seed=seed)
    if nudge:  # the control: the hand, setpoint and all, moved up by a jump's rounding
        world.data.qpos[world.hand.mount_qpos[2]] += nudge
        world.data.ctrl[world.hand.mount_act[2]] += nudge
        world.motion.controller.mount_setpoint[2] += nudge
    if hasattr(policy, "reset"):
        policy.reset()
    trace, moved = [], []
    while True:
        action, _ = policy.predict(obs)
        try:
            obs, _, terminated, truncated, info = env.step(action)
        except PhysicsError as error:  # a failure, counted as one
            trace.append(f"physics error: {error}")
            info = {"is_success": False}
            break
        bits = "".join("1" if c > 0.5 else "0" for c in np.asarray(obs["contact"]).ravel())
        trace.append(f"{np.asarray(action).tolist()}:{bits}")
        moved.append(round(float(world.object_displacements().max()), 6))
        if terminated or truncated:
            break
    wall = time.perf_counter() - start
    controller = getattr(world.motion, "controller", None)
    env.close()
    return {"seed": seed, "is_success": bool(info["is_success"]), "steps": len(trace),
            "displacement": float(info.get("displacement", float("nan"))),
            "error": float(info[error_key]) if error_key else None, "wall": wall,
            "trace": trace, "moved": moved, "nudge": nudge,
            "jumped_substeps": getattr(controller, "jumped_substeps", 0)}


def _done(path: Path) -> set:
    done = set()
    if path.exists():
        for record in _records(path).values():
            done.add((record["row"], record["seed"]))
    return done


def _records(path: Path) -> dict:
    """(row, seed) -> record of a records file (a line cut by a killed run is skipped)."""
    records = {}
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        records[(record["row"], record["seed"])] = record
    return records


def run(keyword: str, value, scenes: int, path: Path, seed_start: int = SEED_START,
        units=None, nudge: float = 0.0, rows: tuple[str, ...] = ROW_NAMES) -> None:
    """Append the missing episodes of ``scenes`` seeds from ``seed_start`` of ``rows`` (or only
    ``units``, (row, seed) pairs) to ``path``; each record names the commit it was made at."""
    from tactofind.bench.provenance import commit

    made_at = commit()
    done = _done(path)
    todo = units or [(row, seed) for seed in range(seed_start, seed_start + scenes)
                     for row in rows]
    spec = {row: (task, keywords, error_key) for row, task, keywords, error_key in ROWS}
    with path.open("a") as out:
        for row, seed in todo:
            if (row, seed) in done:
                continue
            task, keywords, error_key = spec[row]
            record = episode(task, {**keywords, keyword: value}, seed, error_key, nudge)
            out.write(json.dumps({"row": row, **record, "commit": made_at}) + "\n")
            out.flush()


def reset_signature(task: str, keywords: dict, seed: int) -> dict:
    """What a reset leaves (the sensing clock and every observation entry): Identify's and
    Retrieve's resets already probe and tap (the target's presentation), so two values can
    part before the first step."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401

    env = gym.make(task, **keywords)
    obs, _ = env.reset(seed=seed)
    world = env.unwrapped.world
    signature = {"clock": int(world.sensing.clock),
                 "obs": {k: np.asarray(v, float).round(9).tolist() for k, v in obs.items()}}
    env.close()
    return signature


def compare_resets(keyword: str, values: tuple[str, str], path: Path) -> None:
    """For every paired scene whose traces differ, whether the two values' resets already
    differ (one JSON line per scene)."""
    spec = {row: (task, keywords) for row, task, keywords, _ in ROWS}
    done = _done(path)
    with path.open("a") as out:
        for row, seed in differing(keyword, values):
            if (row, seed) in done:
                continue
            task, keywords = spec[row]
            a, b = (reset_signature(task, {**keywords, keyword: _value(v)}, seed) for v in values)
            out.write(json.dumps({"row": row, "seed": seed, "reset_differs": a != b,
                                  "clocks": [a["clock"], b["clock"]]}) + "\n")
            out.flush()


def differing(keyword: str, values: tuple[str, str]) -> list:
    """(row, seed) of the paired scenes whose traces differ."""
    off, on = (_records(RESULTS / f"agreement_{keyword}_{v}.jsonl") for v in values)
    return [key for key in sorted(off) if key in on and _parting(off[key], on[key])]


def _mean_se(values) -> tuple[float, float]:
    """The bench layer's mean ± SE, with None (a row without that figure) as missing."""
    from tactofind.bench.stats import mean_se

    return mean_se([float("nan") if v is None else float(v) for v in values])


def _figure(a: list[dict], b: list[dict], key: str, scale: float = 100.0) -> tuple[str, bool]:
    """Means of ``key`` before -> after (x ``scale``) and whether they agree: within 10 %, or
    the paired difference within 2 standard errors (small means)."""
    ma, mb = _mean_se([r[key] for r in a]), _mean_se([r[key] for r in b])
    if math.isnan(ma[0]):
        return "-", True
    paired = _mean_se([y[key] - x[key] for x, y in zip(a, b, strict=True)
                       if x[key] is not None and y[key] is not None])
    close = abs(mb[0] - ma[0]) <= 0.10 * abs(ma[0])
    return (f"{ma[0] * scale:.2f} → {mb[0] * scale:.2f} ({paired[0] * scale:+.2f} ± "
            f"{paired[1] * scale:.2f})"), close


def _parting(a: dict, b: dict) -> dict | None:
    """Where two paired episodes' traces part: None when every probe and tap result (and
    action) is the same; else the first differing step, what each did there, and how far
    the objects had been pushed before it."""
    ta, tb = a.get("trace"), b.get("trace")
    if ta is None or tb is None or ta == tb:
        return None
    k = next((i for i, (x, y) in enumerate(zip(ta, tb, strict=False)) if x != y), min(len(ta), len(tb)))
    moved = a.get("moved") or []
    return {"step": k + 1, "steps": (len(ta), len(tb)),
            "was": ta[k] if k < len(ta) else "(ended)", "now": tb[k] if k < len(tb) else "(ended)",
            "pushed_before": moved[k - 1] if 0 < k <= len(moved) else 0.0}


def _cause(parting: dict, baseline: dict, nudged: dict | None, reset: dict | None) -> str:
    """A differing scene's cause, from its records: whether the resets already differ (the
    target's presentation taps), whether stepping itself parts under a nudge the size of a
    jump's rounding (the scene is chaotic at that scale), and how far the objects had been
    pushed before the traces parted."""
    if reset is not None and reset["reset_differs"]:
        return ("parted in the reset (the target's presentation taps; the reset's clocks "
                f"{reset['clocks'][0]} and {reset['clocks'][1]} substeps)")
    pushed = parting["pushed_before"]
    before = (f"an object pushed {pushed * 100:.1f} cm before" if pushed >= 1e-4
              else "no object moved before")
    if nudged is None:
        return before
    control = _parting(baseline, nudged)
    if control is None:
        return f"{before}; stepping with the nudge keeps the baseline's results"
    return f"{before}; stepping with the nudge parts too (step {control['step']})"


def _made_at(off: dict, on: dict, default: str) -> str:
    """The summary's sentence naming the commits the paired records were made at, per row
    where rows differ (records written before they named one: at ``default``)."""
    commits: dict[str, set] = {}
    for key in off.keys() & on.keys():
        for record in (off[key], on[key]):
            commits.setdefault(key[0], set()).add(record.get("commit", default or "unrecorded"))
    rows: dict[str, list[str]] = {}
    for row in ROW_NAMES:
        if row in commits:
            rows.setdefault(" and ".join(sorted(commits[row])), []).append(f"`{row}`")
    if not rows or set(rows) == {"unrecorded"}:
        return ""
    if len(rows) == 1:
        return f" The records were made at {next(iter(rows))}."
    parts = [f"{commit} ({', '.join(names)})" for commit, names in rows.items()]
    return f" The records were made at {'; '.join(parts)}."


def summarise(keyword: str, values: tuple[str, str], out: Path, made_at: str = "") -> None:
    from tactofind.bench.provenance import provenance

    off, on = (_records(RESULTS / f"agreement_{keyword}_{v}.jsonl") for v in values)
    resets_path = RESULTS / f"agreement_{keyword}_resets.jsonl"
    resets = _records(resets_path) if resets_path.exists() else {}
    control_path = RESULTS / f"agreement_{keyword}_{values[0]}_nudged.jsonl"
    control = _records(control_path) if control_path.exists() else {}
    nudges = {r.get("nudge") for r in control.values()}
    nudge_text = ", ".join(f"{n:g} m" for n in sorted(n for n in nudges if n)) or "-"
    seeds = sorted({seed for _, seed in off if any(k[1] == seed for k in on)})
    made = _made_at(off, on, made_at)
    lines = [f"# Agreement: `{keyword}={values[1]}` against `{keyword}={values[0]}`", "",
             "Scripted policy (the paper's method), default world, the same development scenes "
             f"(seeds {seeds[0]:,}..{seeds[-1]:,}) with the keyword at each value, paired by "
             f"seed, each value in its own process.{made} "
             "Success: paired difference ± its standard error (passes within 2 SE); "
             "displacement and error: means, then the paired difference ± its standard error "
             "(pass within 10 % of the mean). Same results: the share of scenes whose every "
             "action and every probe and tap result (the contacts each step reported) is "
             "identical.", "",
             f"| row | scenes | success ({values[0]}) | success ({values[1]}) | paired diff | "
             "pass | displacement cm | error cm | same results | s / episode |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    passed_all, failed = True, []
    partings = []
    for row, *_ in ROWS:
        keys = sorted(k for k in off if k[0] == row and k in on)
        if not keys:
            continue
        a = [off[k] for k in keys]
        b = [on[k] for k in keys]
        sa, sb = _mean_se([r["is_success"] for r in a]), _mean_se([r["is_success"] for r in b])
        diff = _mean_se([float(y["is_success"]) - float(x["is_success"]) for x, y in zip(a, b, strict=True)])
        ok = abs(diff[0]) <= 2 * diff[1] if diff[1] > 0 else diff[0] == 0

        displacement, ok_d = _figure(a, b, "displacement")
        error, ok_e = _figure(a, b, "error")
        wall = f"{_mean_se([r['wall'] for r in a])[0]:.1f} → {_mean_se([r['wall'] for r in b])[0]:.1f}"
        row_ok = ok and ok_d and ok_e
        passed_all &= row_ok
        failed += [] if row_ok else [row]
        parted = [(row, k[1], _parting(x, y), x, y) for k, x, y in zip(keys, a, b, strict=True)]
        parted = [p for p in parted if p[2] is not None]
        partings += parted
        same = 1 - len(parted) / len(keys)
        lines.append(f"| {row} | {len(keys)} | {sa[0]:.1%} | {sb[0]:.1%} | "
                     f"{diff[0]:+.1%} ± {diff[1]:.1%} | {'yes' if row_ok else '**no**'} | "
                     f"{displacement} | {error} | {same:.0%} | {wall} |")
    lines += ["", "Agreement passes on every row." if passed_all else
              f"Agreement **fails** on: {', '.join(failed)}."]
    if partings:
        in_reset = [p for p in partings if resets.get((p[0], p[1]), {}).get("reset_differs")]
        after = [p for p in partings if p not in in_reset]
        pushed = sum(p[2]["pushed_before"] >= 1e-4 for p in after)
        checked = [p for p in after if (p[0], p[1]) in control]
        chaotic = sum(_parting(p[3], control[(p[0], p[1])]) is not None for p in checked)
        text = [f"{len(partings)} scenes."]
        if resets:
            text.append(f"{len(in_reset)} of them part in the reset already (Identify's and "
                        "Retrieve's resets present the target and tap it, pushing it; resets "
                        f"compared for {len(resets)} scenes).")
        text.append(f"Of the {len(after)} that part after the reset, in {pushed} an object "
                    "had been pushed before the traces parted.")
        if checked:
            text.append(f"Control: {len(checked)} of these replayed with "
                        f"`{keyword}={values[0]}` and the hand nudged {nudge_text} up after reset "
                        f"(what a jump's rounding moves it); {chaotic} of those part from the "
                        "baseline too, so there stepping itself parts at that scale: contact "
                        "amplifies a difference of that size. The rest part at the jump's own "
                        "difference, which one nudge does not reproduce.")
        lines += ["", "## Scenes whose results differ", "", " ".join(text), "",
                  f"| row | seed | first differing step | {values[0]} | {values[1]} | "
                  f"steps | success ({values[0]} → {values[1]}) | cause |",
                  "|---|---|---|---|---|---|---|---|"]
        for row, seed, parting, x, y in partings:
            lines.append(f"| {row} | {seed} | {parting['step']} | `{parting['was']}` | "
                         f"`{parting['now']}` | {parting['steps'][0]} → {parting['steps'][1]} | "
                         f"{x['is_success']} → {y['is_success']} | "
                         f"{_cause(parting, x, control.get((row, seed)), resets.get((row, seed)))} |")
    lines += ["", *provenance(f"{seeds[0]}..{seeds[-1]} (development)", 0.0,
                              "1 process per value")]
    out.write_text("\n".join(lines) + "\n")
    print(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keyword", required=True)
    parser.add_argument("--value", help="the keyword's value for this process (true/false/...)")
    parser.add_argument("--scenes", type=int, default=30)
    parser.add_argument("--seed-start", type=int, default=SEED_START,
                        help="first seed (split a run over processes by seed ranges)")
    parser.add_argument("--summarise", action="store_true")
    parser.add_argument("--values", nargs=2, default=("false", "true"),
                        help="the baseline value and the lever's, for --summarise")
    parser.add_argument("--nudge", type=float, default=0.0,
                        help="replay only the differing scenes with the mount moved this far "
                             "(m) after reset: the control run")
    parser.add_argument("--resets", action="store_true",
                        help="for the scenes that differ, whether the resets already differ")
    parser.add_argument("--made-at", default="",
                        help="for --summarise: the commit the records without one were made at")
    parser.add_argument("--rows", nargs="+", choices=ROW_NAMES, default=ROW_NAMES,
                        metavar="ROW", help=f"rows to run (default: all of {', '.join(ROW_NAMES)})")
    args = parser.parse_args()
    if args.summarise:
        summarise(args.keyword, tuple(args.values), RESULTS / f"agreement_{args.keyword}.md",
                  args.made_at)
        return
    if args.resets:
        compare_resets(args.keyword, tuple(args.values),
                       RESULTS / f"agreement_{args.keyword}_resets.jsonl")
        return
    if args.value is None:
        parser.error("--value is required unless --summarise or --resets")
    if args.nudge:
        units = differing(args.keyword, tuple(args.values))
        run(args.keyword, _value(args.value), 0,
            RESULTS / f"agreement_{args.keyword}_{args.value}_nudged.jsonl", units=units,
            nudge=args.nudge)
        return
    run(args.keyword, _value(args.value), args.scenes,
        RESULTS / f"agreement_{args.keyword}_{args.value}.jsonl", args.seed_start,
        rows=tuple(args.rows))


if __name__ == "__main__":
    main()
