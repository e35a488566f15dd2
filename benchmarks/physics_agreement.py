"""Does a speed lever keep the physics? Scripted episodes with a world keyword on and off, paired.

Runs the paper's scripted policy on the same development scenes (seeds below 1,000,000) once
per value of one world keyword, one value per process, and appends one JSON line per episode
to ``--records`` (a stopped run resumes). ``--summarise`` writes the paired comparison: success
rates and their paired difference (within 2 standard errors passes), mean displacement and
center error (within 10 % passes).

    python benchmarks/physics_agreement.py --keyword island_sleep --value false --scenes 30 &
    python benchmarks/physics_agreement.py --keyword island_sleep --value true --scenes 30
    python benchmarks/physics_agreement.py --keyword island_sleep --summarise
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
# (row, task id, env keywords, the info key of the row's error figure or None)
ROWS = (
    ("Localize-v0, 1 object", "TactoFind/Localize-v0", {"num_objects": 1}, "center_error"),
    ("Localize-v0, 3 objects", "TactoFind/Localize-v0", {}, "center_error"),
    ("Identify-v0", "TactoFind/Identify-v0", {}, None),
    ("Grasp-v0", "TactoFind/Grasp-v0", {}, None),
    ("Retrieve-v0", "TactoFind/Retrieve-v0", {}, None),
)
SEED_START = 2_000  # development seeds


def _value(text: str):
    named = {"true": True, "false": False, "none": None}
    if text.lower() in named:
        return named[text.lower()]
    try:
        return float(text)
    except ValueError:
        return text


def episode(task: str, keywords: dict, seed: int, error_key: str | None) -> dict:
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
            "trace": trace, "moved": moved,
            "jumped_substeps": getattr(controller, "jumped_substeps", 0)}


def run(keyword: str, value, scenes: int, path: Path, seed_start: int = SEED_START) -> None:
    done = set()
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                record = json.loads(line)
            except json.JSONDecodeError:  # a line cut by a killed run
                continue
            done.add((record["row"], record["seed"]))
    with path.open("a") as out:
        for seed in range(seed_start, seed_start + scenes):
            for row, task, keywords, error_key in ROWS:
                if (row, seed) in done:
                    continue
                record = episode(task, {**keywords, keyword: value}, seed, error_key)
                out.write(json.dumps({"row": row, **record}) + "\n")
                out.flush()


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
    close = abs(mb[0] - ma[0]) <= 0.10 * abs(ma[0]) or abs(paired[0]) <= 2 * paired[1]
    return f"{ma[0] * scale:.2f} → {mb[0] * scale:.2f}", close


def summarise(keyword: str, values: tuple[str, str], out: Path) -> None:
    from tactofind.bench.provenance import provenance

    def load(value):
        path = RESULTS / f"agreement_{keyword}_{value}.jsonl"
        records = {}
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            records[(r["row"], r["seed"])] = r
        return records

    off, on = (load(v) for v in values)
    lines = [f"# Agreement: `{keyword}={values[1]}` against `{keyword}={values[0]}`", "",
             "Scripted policy (the paper's method), default world, the same development scenes "
             f"(seeds from {SEED_START:,}) with the keyword at each value, paired by seed. "
             "Success: paired difference ± its standard error (passes within 2 SE); "
             "displacement and error: means (pass within 10 %, or within 2 SE of the paired "
             "difference where the mean is small).", "",
             f"| row | scenes | success ({values[0]}) | success ({values[1]}) | paired diff | "
             "pass | displacement cm | error cm | s / episode |",
             "|---|---|---|---|---|---|---|---|---|"]
    passed_all = True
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
        lines.append(f"| {row} | {len(keys)} | {sa[0]:.1%} | {sb[0]:.1%} | "
                     f"{diff[0]:+.1%} ± {diff[1]:.1%} | {'yes' if row_ok else '**no**'} | "
                     f"{displacement} | {error} | {wall} |")
    lines += ["", f"Agreement {'passes' if passed_all else '**fails**'} on every row.", "",
              *provenance(f"{SEED_START}.. (development)", 0.0, "1 process per value")]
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
    args = parser.parse_args()
    if args.summarise:
        summarise(args.keyword, tuple(args.values), RESULTS / f"agreement_{args.keyword}.md")
        return
    if args.value is None:
        parser.error("--value is required unless --summarise")
    run(args.keyword, _value(args.value), args.scenes,
        RESULTS / f"agreement_{args.keyword}_{args.value}.jsonl", args.seed_start)


if __name__ == "__main__":
    main()
