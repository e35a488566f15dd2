"""The paper's localization metrics: K-means on an occupancy map, matching to true centers."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import linear_sum_assignment
from sklearn.cluster import KMeans
from threadpoolctl import ThreadpoolController

SUCCESS_RADIUS = 0.075  # m, Table I: every true center within 7.5 cm of a predicted one
TIGHT_RADIUS = 0.03  # m, the stricter success_3cm


_THREADPOOLS: ThreadpoolController | None = None


def _threadpools() -> ThreadpoolController:
    """The loaded thread pools, scanned once per process (a scan costs more than the K-means)."""
    global _THREADPOOLS
    if _THREADPOOLS is None:
        _THREADPOOLS = ThreadpoolController()
    return _THREADPOOLS


def _repeat_unique(points: np.ndarray, k: int) -> np.ndarray:
    """The centers of a map with at most k distinct points: each distinct point (sorted), then
    repeated to k."""
    uniq = np.unique(points, axis=0)
    return np.resize(uniq, (k, 2)) if len(uniq) < k else uniq


def kmeans_centers(points: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
    """(k, 2) cluster centers of occupied cell centers (fewer points than k: repeat them).
    scikit-learn's KMeans (n_init=4, random_state=seed): Retrieve's and the policies', and
    Localize's answer in the published localization tables (``fast_kmeans_centers`` since)."""
    points = np.asarray(points, float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros((k, 2))
    if len(np.unique(points, axis=0)) <= k:
        return _repeat_unique(points, k)
    # One OpenMP thread: the maps are tiny, and OpenMP's thread pool deadlocks in processes
    # forked after it started (AsyncVectorEnv and SubprocVecEnv fork on Linux).
    with _threadpools().limit(limits=1, user_api="openmp"):
        return KMeans(n_clusters=k, n_init=4, random_state=seed).fit(points).cluster_centers_


FAST_KMEANS_INITS = 16  # k-means++ starts, run side by side (one numpy batch) per call
FAST_KMEANS_MAX_ITER = 100  # Lloyd iterations at most (maps of tens of cells take 2-5)


@lru_cache(maxsize=64)
def _kmeanspp_draws(seed: int, n_init: int, k: int, trials: int) -> np.ndarray:
    """(k, n_init, trials) uniforms in [0, 1) from ``np.random.default_rng(seed)`` for
    k-means++ seeding: [0, i, 0] picks start i's first center, [c, i, :] its candidates for
    center c. Drawn once per arguments, so a map always gets the same answer."""
    out = np.random.default_rng(seed).random((k, n_init, trials))
    out.setflags(write=False)
    return out


def _distinct_sorted(points: np.ndarray) -> np.ndarray | None:
    """``np.unique(points, axis=0)`` when no two rows are equal (cheaper), else None."""
    rows = points[np.lexsort((points[:, 1], points[:, 0]))]
    if len(rows) > 1 and ((rows[1:] == rows[:-1]).all(axis=1)).any():
        return None
    return rows


def fast_kmeans_centers(points: np.ndarray, k: int, seed: int = 0,
                        n_init: int = FAST_KMEANS_INITS) -> np.ndarray:
    """(k, 2) cluster centers with the contract of ``kmeans_centers`` (no points: zeros; at
    most k distinct points: those, sorted, repeated to k), from a small numpy K-means instead
    of scikit-learn's, whose per-call overhead is 1-2 ms: greedy k-means++ seeding as
    scikit-learn's (2 + log k candidates per center, the one that lowers the potential most)
    from fixed draws of ``default_rng(seed)``, ``n_init`` starts in one batch, Lloyd's
    iterations until no label changes, the start of lowest inertia kept, its centers sorted
    by x, then y. Deterministic (the same map gives the same centers); ~0.1 ms on a map of
    tens of cells. Localize's answer and progress reward use it; ``kmeans_centers`` stays
    for Retrieve and the policies."""
    x = np.asarray(points, float).reshape(-1, 2)
    n = len(x)
    if n == 0:
        return np.zeros((k, 2))
    if n <= k:
        rows = _distinct_sorted(x)
        rows = np.unique(x, axis=0) if rows is None else rows
        return np.resize(rows, (k, 2)) if len(rows) < k else rows
    px, py = x[:, 0], x[:, 1]
    dist = px[:, None] - px  # (n, n) squared distances dx^2 + dy^2, zero diagonal
    dy = py[:, None] - py
    dist *= dist
    dy *= dy
    dist += dy
    zero = dist == 0.0
    if np.count_nonzero(zero) > n and n - np.tril(zero, -1).any(axis=1).sum() <= k:
        return _repeat_unique(x, k)  # duplicates leave at most k distinct points
    trials = 2 + int(math.log(k))
    draws = _kmeanspp_draws(int(seed), int(n_init), int(k), trials)
    starts = np.arange(n_init)
    chosen = np.empty((k, n_init), np.intp)
    chosen[0] = np.minimum((draws[0, :, 0] * n).astype(np.intp), n - 1)
    closest = dist[chosen[0]]  # (n_init, n) squared distance to the nearest center so far
    for c in range(1, k):
        cum = closest.cumsum(axis=1)
        target = draws[c] * cum[:, -1:]  # (n_init, trials), uniform in the total weight
        cum[:, -1] = np.inf  # the last point when rounding puts a target at the total
        # the first point whose cumulative weight passes the target (never one of weight 0)
        cand = (cum[:, None, :] > target[:, :, None]).argmax(axis=2)
        trial = np.minimum(closest[:, None, :], dist[cand])  # (n_init, trials, n)
        best = trial.sum(axis=2).argmin(axis=1)
        chosen[c] = cand[starts, best]
        if c < k - 1:
            closest = trial[starts, best]
    # Lloyd's iterations on every start at once: center j of start i at index i * k + j
    order = chosen.T.ravel()
    cx, cy = px[order], py[order]
    weights_x, weights_y = np.repeat(px, n_init), np.repeat(py, n_init)  # as labels.ravel()
    offset = starts * k
    size = n_init * k
    col_x, col_y = px[:, None], py[:, None]
    d = dist[:, order]  # (n, n_init * k) squared distances point - center: the seeds are points
    labels = d.reshape(n, n_init, k).argmin(axis=2)  # (n, n_init)
    for _ in range(FAST_KMEANS_MAX_ITER):
        flat = (labels + offset).ravel()
        count = np.bincount(flat, minlength=size)
        sum_x = np.bincount(flat, weights_x, size)
        sum_y = np.bincount(flat, weights_y, size)
        if count.all():
            cx, cy = sum_x / count, sum_y / count
        else:  # an emptied cluster keeps its center
            filled, safe = count > 0, np.maximum(count, 1)
            cx, cy = np.where(filled, sum_x / safe, cx), np.where(filled, sum_y / safe, cy)
        d = col_x - cx
        dy = col_y - cy
        d *= d
        dy *= dy
        d += dy
        new = d.reshape(n, n_init, k).argmin(axis=2)
        settled = new.tobytes() == labels.tobytes()
        labels = new
        if settled:  # no label changed: the centers are their clusters' means
            break
    # each start's inertia: the distances to the nearest centers (by index: the faster read)
    nearest = d.reshape(n * n_init, k)[np.arange(n * n_init), labels.ravel()]
    best = int(nearest.reshape(n, n_init).sum(axis=0).argmin())
    bx, by = cx[best * k:best * k + k], cy[best * k:best * k + k]
    order = np.lexsort((by, bx))  # sorted by x, then y, as the few-points answer
    return np.column_stack((bx[order], by[order]))


def _assignment(predicted: np.ndarray, truth: np.ndarray):
    """The best one-to-one assignment of true to predicted centers: (true rows, predicted
    columns, distance matrix)."""
    diff = truth[:, None, :2] - predicted[None, :, :2]
    cost = np.sqrt(np.add.reduce(diff * diff, axis=2))  # np.linalg.norm(diff, axis=2)
    rows, cols = linear_sum_assignment(cost)
    return rows, cols, cost


def match_centers(predicted: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Distances between true and predicted centers under the best one-to-one assignment."""
    rows, cols, cost = _assignment(predicted, truth)
    return cost[rows, cols]


def matched_objects(predicted: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """The true object each predicted center stands for under the same best one-to-one
    assignment (ground truth, for scoring): an index into ``truth`` per predicted center, -1
    for a center left over (more centers than objects)."""
    rows, cols, _ = _assignment(predicted, truth)
    objects = np.full(len(predicted), -1, int)
    objects[cols] = rows
    return objects


def localization_metrics(predicted: np.ndarray, truth: np.ndarray) -> dict:
    """The paper's scores of K predicted centers against the true ones: ``center_error`` (m,
    mean distance under the best one-to-one matching), ``is_success`` (every true center
    matched within 7.5 cm) and ``success_3cm`` (within 3 cm). A prediction with a different
    number of centers than objects (K unknown) never succeeds."""
    errors = match_centers(predicted, truth)
    same_count = len(predicted) == len(truth)
    return {
        "center_error": float(errors.mean()),
        "is_success": bool(same_count and np.all(errors <= SUCCESS_RADIUS)),
        "success_3cm": bool(same_count and np.all(errors <= TIGHT_RADIUS)),
    }


def noisy_centers(rng: np.random.Generator, truth: np.ndarray, mean_error: float) -> np.ndarray:
    """(n, 2) centers with Gaussian noise whose mean distance from ``truth`` is ``mean_error``
    (sigma per axis = mean_error * sqrt(2 / pi))."""
    sigma = mean_error * np.sqrt(2.0 / np.pi)
    return truth[:, :2] + rng.normal(0.0, sigma, (len(truth), 2))
