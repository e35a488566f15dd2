"""How much of the scripted identification's accuracy survives fewer taps (a learned agent's goal).

A learned Identify-v1 agent's goal is the scripted accuracy with at most 60 % of the
scripted taps. This measures what stopping early costs when the answer is the scripted one
(the candidate most similar to the target by the shipped touch encoder, ``candidate_similarity``
of ``tactofind_policies.rl.features``), with the taps an agent in candidate actions can choose
(``tactofind_policies.rl.candidate_tapping``):

- ``in order``: the scripted order, every level of candidate 0, then candidate 1, ...
- ``round robin``: one tap of each unfinished candidate in turn.
- ``eliminate``: ``k`` taps of every candidate, then only the ``m`` most similar are finished.

For each episode the full tapping (every candidate finished) sets the episode's tap count; the
answer is read after ``f`` x that many taps, for each fraction ``f``. Ground truth (the target's
index) scores the answers and is read by this script only.

    python benchmarks/identify_tap_budget.py --episodes 100 --fidelity kinematic
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from tactofind.bench.provenance import RESULTS as RESULTS_DIR
from tactofind.bench.stats import table_head, table_row
from tactofind_envs.seeds import EVAL_SEED_START
from tactofind_envs.world import FIDELITIES

RESULTS = RESULTS_DIR / "identify_tap_budget.md"
FRACTIONS = (0.2, 0.4, 0.6, 0.8, 1.0)
ELIMINATIONS = ((3, 2), (5, 2), (5, 3))  # (taps of every candidate, candidates finished)


def make_env(fidelity: str):
    from tactofind_policies.rl.harness import make_env as make

    kwargs = {} if fidelity == "physics" else {"fidelity": fidelity}
    return make("TactoFind/Identify-v1", "primitive", similarity="encoder",
                actions="candidate", **kwargs)


def next_tap(order: str, obs: dict, mask: np.ndarray, counts: np.ndarray, step: int,
             elimination: tuple[int, int] | None) -> int | None:
    """The candidate to tap next under ``order`` (None: tapping is over)."""
    from tactofind_policies.rl.features import KEY

    open_ = np.flatnonzero(mask)
    if len(open_) == 0:
        return None
    if order == "in order":
        return int(open_[0])
    if order == "round robin":
        return int(open_[step % len(open_)])
    k, m = elimination
    first = [j for j in open_ if counts[j] < k]
    if first:
        return int(first[0])
    best = [j for j in np.argsort(-obs[KEY])[:m] if mask[j]]
    return int(best[0]) if best else None


def episode(env, seed: int, order: str, elimination=None) -> tuple[list[int], int]:
    """(answer after each tap, the target's index) of one episode tapped in ``order``."""
    from tactofind_policies.rl.features import KEY

    obs, _ = env.reset(seed=seed)
    n = env.unwrapped.num_objects
    counts = np.zeros(n, int)
    answers = [int(np.argmax(obs[KEY]))]
    while True:
        j = next_tap(order, obs, env.action_masks()[:n], counts, len(answers) - 1, elimination)
        if j is None:
            break
        obs, _, terminated, truncated, _ = env.step(j)
        counts[j] += 1
        answers.append(int(np.argmax(obs[KEY])))
        if terminated or truncated:
            break
    return answers, int(env.unwrapped.target_index)


def hit_at(answers: list[int], target: int, full: int, fraction: float) -> bool:
    """Is the answer after ``fraction`` x ``full`` taps the target?"""
    return answers[min(int(np.floor(fraction * full)), len(answers) - 1)] == target


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed-start", type=int, default=EVAL_SEED_START)
    parser.add_argument("--fidelity", default="kinematic", choices=FIDELITIES)
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes={args.episodes}: must be at least 1")
    from tactofind.bench.provenance import provenance
    from tactofind.bench.stats import fmt_rate
    from tactofind.bench.threads import single_threaded
    from tactofind_envs.atomic import atomic_write

    single_threaded()
    start = time.perf_counter()
    env = make_env(args.fidelity)
    seeds = range(args.seed_start, args.seed_start + args.episodes)
    runs = {order: [episode(env, s, order) for s in seeds] for order in ("in order", "round robin")}
    full = [len(answers) - 1 for answers, _ in runs["in order"]]
    lines = [
        "# Identify-v1: the scripted answer after fewer taps",
        "",
        *"\n\n".join(__doc__.split("\n\n")[1:4]).splitlines(),
        "",
        f"{args.episodes} episodes, {args.fidelity} world. Full tapping: "
        f"{np.mean(full):.1f} taps per episode. Accuracy with its 95 % Wilson interval:",
        "",
        *table_head("taps (share of the episode's full tapping)",
                    *(f"{int(100 * f)} %" for f in FRACTIONS)),
    ]
    for order, results in runs.items():
        cells = []
        for f in FRACTIONS:
            hits = [hit_at(answers, target, n, f) for (answers, target), n in zip(results, full,
                                                                                   strict=True)]
            cells.append(fmt_rate(hits))
        lines.append(table_row(order, *cells))
    lines += ["", *table_head("eliminate (k taps each, then the m most similar finished)", "taps",
                              "share of full", "accuracy")]
    for k, m in ELIMINATIONS:
        results = [episode(env, s, "eliminate", (k, m)) for s in seeds]
        taps = [len(answers) - 1 for answers, _ in results]
        hits = [answers[-1] == target for answers, target in results]
        lines.append(f"| k={k}, m={m} | {np.mean(taps):.1f} | "
                     f"{100 * np.mean(taps) / np.mean(full):.0f} % | {fmt_rate(hits)} |")
    env.close()
    lines += ["", *provenance(f"{args.seed_start}..{args.seed_start + args.episodes - 1}",
                             time.perf_counter() - start, "1 process")]
    atomic_write(Path(args.out), "\n".join(lines) + "\n")
    print(Path(args.out).read_text())
    return 0

