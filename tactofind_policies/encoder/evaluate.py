"""The paper's identification protocol on a touch dataset, for any embedder.

A trial draws ``candidates`` distinct objects of the split and one of them as the target. The
target is touched at a known pose (one of its sequences: the touch "outside the bin"); every
candidate is touched once at another pose (the target's candidate uses a different pose than the
query). The trial succeeds when the target's candidate has the highest cosine similarity to the
query. Accuracy is reported with its standard error, ``sqrt(p (1 - p) / trials)``.

An embedder is anything with ``embed_batch(list of (points, finger, tap)) -> (B, D)`` unit rows:
the learned ``TouchEncoder`` or the ``RadialHistogramMatcher`` baseline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dataset import TouchDataset


@dataclass
class Trial:
    """Indices into the flat sequence list: the query, the candidates, and the right answer."""

    query: int
    candidates: list[int]
    answer: int  # position of the target in ``candidates``


def flatten(dataset: TouchDataset) -> tuple[list, dict[str, list[int]]]:
    """All sequences as a flat list, plus each object's indices into it."""
    flat, index = [], {}
    for name in dataset.objects:
        index[name] = []
        for seq in dataset.by_object[name]:
            index[name].append(len(flat))
            flat.append(seq)
    return flat, index


def make_trials(index: dict[str, list[int]], candidates: int, trials: int,
                seed: int = 0) -> list[Trial]:
    """Draw the trials (deterministic given seed); targets need two poses."""
    if candidates < 2:
        raise ValueError(f"candidates must be >= 2, got {candidates}")
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    names = [n for n, idx in index.items() if idx]
    targets = [n for n in names if len(index[n]) >= 2]
    if len(names) < candidates or not targets:
        raise ValueError(
            f"need at least {candidates} objects with sequences (and one with two poses) "
            f"for {candidates} candidates; the dataset has {len(names)} objects"
        )
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(trials):
        target = targets[rng.integers(len(targets))]
        others = [n for n in names if n != target]
        chosen = [target] + [others[i] for i in rng.choice(len(others), candidates - 1,
                                                           replace=False)]
        order = rng.permutation(candidates)
        chosen = [chosen[i] for i in order]
        q, t = rng.choice(index[target], size=2, replace=False)
        cands = [int(t) if n == target else int(index[n][rng.integers(len(index[n]))])
                 for n in chosen]
        out.append(Trial(int(q), cands, int(np.flatnonzero(order == 0)[0])))
    return out


def accuracy_with_error(successes: np.ndarray) -> tuple[float, float]:
    """Mean success and its standard error."""
    p = float(np.mean(successes))
    return p, math.sqrt(max(p * (1.0 - p), 0.0) / len(successes))


def evaluate(embedder, dataset: TouchDataset, candidates: int = 5, trials: int = 500,
             seed: int = 0, min_points: int = 1) -> dict:
    """Run the protocol; returns accuracy, stderr and counts (fractions, not percent)."""
    data = dataset.filtered(min_points=min_points)
    flat, index = flatten(data)
    plan = make_trials(index, candidates, trials, seed)
    used = sorted({i for tr in plan for i in [tr.query, *tr.candidates]})
    emb = np.zeros((len(flat), 0), dtype=np.float32)
    if used:
        z = np.asarray(embedder.embed_batch([flat[i].as_tuple() for i in used]))
        emb = np.zeros((len(flat), z.shape[1]), dtype=np.float32)
        emb[used] = z
    hits = np.array([int(np.argmax(emb[tr.candidates] @ emb[tr.query])) == tr.answer
                     for tr in plan], dtype=np.float64)
    acc, err = accuracy_with_error(hits)
    return {
        "accuracy": acc, "stderr": err, "trials": trials, "candidates": candidates,
        "objects": len(index), "sequences": len(flat), "chance": 1.0 / candidates,
        "seed": seed,
    }


def format_result(res: dict) -> str:
    """'71.2% +- 2.0% (500 trials, 5 candidates, 30 objects; chance 20.0%)'."""
    return (f"{100 * res['accuracy']:.1f}% +- {100 * res['stderr']:.1f}% "
            f"({res['trials']} trials, {res['candidates']} candidates, {res['objects']} objects; "
            f"chance {100 * res['chance']:.1f}%)")
