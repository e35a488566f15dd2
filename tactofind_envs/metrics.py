"""The paper's localization metrics: K-means on an occupancy map, matching to true centers."""

from __future__ import annotations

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


def kmeans_centers(points: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
    """(k, 2) cluster centers of occupied cell centers (fewer points than k: repeat them)."""
    points = np.asarray(points, float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros((k, 2))
    if len(np.unique(points, axis=0)) <= k:
        uniq = np.unique(points, axis=0)
        return np.resize(uniq, (k, 2)) if len(uniq) < k else uniq
    # One OpenMP thread: the maps are tiny, and OpenMP's thread pool deadlocks in processes
    # forked after it started (AsyncVectorEnv and SubprocVecEnv fork on Linux).
    with _threadpools().limit(limits=1, user_api="openmp"):
        return KMeans(n_clusters=k, n_init=4, random_state=seed).fit(points).cluster_centers_


def match_centers(predicted: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Distances between true and predicted centers under the best one-to-one assignment."""
    cost = np.linalg.norm(truth[:, None, :2] - predicted[None, :, :2], axis=2)
    rows, cols = linear_sum_assignment(cost)
    return cost[rows, cols]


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
