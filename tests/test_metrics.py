"""The localization metrics' K-means: the fast numpy one (Localize's reward and answer) against
the contract of the scikit-learn one (``kmeans_centers``), and the answer's scores."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.components import ProbeGrid
from tactofind_envs.metrics import (
    fast_kmeans_centers,
    kmeans_centers,
    localization_metrics,
    match_centers,
)
from tactofind_envs.tasks.localize import LOSS_CAP

CELLS = ProbeGrid(0.05).centers


def _inertia(points: np.ndarray, centers: np.ndarray) -> float:
    return float(((points[:, None] - centers[None]) ** 2).sum(-1).min(axis=1).sum())


def _blob_map(rng: np.random.Generator, k: int) -> np.ndarray:
    """Occupied cell centers of k random round objects, some cells missed (random probing)."""
    centers = rng.uniform(-0.2, 0.2, (k, 2))
    radius = rng.uniform(0.02, 0.08, k)
    hit = (np.linalg.norm(CELLS[:, None] - centers[None], axis=2) < radius).any(axis=1)
    return CELLS[hit & (rng.random(len(CELLS)) < rng.uniform(0.3, 1.0))]


@pytest.mark.parametrize("k", range(1, 9))
def test_separated_clusters_found(k):
    rng = np.random.default_rng(k)
    for _ in range(5):
        # k tight clusters on a 3 x 3 lattice 0.3 m apart, 5-40 points each
        truth = rng.permutation(np.array([(x, y) for x in (-0.3, 0.0, 0.3)
                                          for y in (-0.3, 0.0, 0.3)]))[:k]
        sizes = rng.integers(5, 41, k)
        points = np.vstack([c + rng.normal(0.0, 0.02, (s, 2)) for c, s in zip(truth, sizes, strict=True)])
        means = np.array([points[sum(sizes[:j]):sum(sizes[:j + 1])].mean(axis=0) for j in range(k)])
        centers = fast_kmeans_centers(points, k)
        assert centers.shape == (k, 2)
        np.testing.assert_allclose(np.sort(match_centers(centers, means)), 0.0, atol=1e-12)


def test_deterministic_for_a_seed():
    rng = np.random.default_rng(0)
    for _ in range(50):
        k = int(rng.integers(2, 7))
        points = _blob_map(rng, k)
        first = fast_kmeans_centers(points, k, seed=3)
        assert np.array_equal(first, fast_kmeans_centers(points.copy(), k, seed=3))
        other = fast_kmeans_centers(points, k, seed=4)  # another seed: another valid answer
        assert other.shape == first.shape and np.isfinite(other).all()


def test_small_and_duplicate_maps_follow_the_kmeans_centers_contract():
    assert np.array_equal(fast_kmeans_centers(np.zeros((0, 2)), 3), np.zeros((3, 2)))
    rng = np.random.default_rng(1)
    for _ in range(300):
        k = int(rng.integers(1, 9))
        n = int(rng.integers(1, k + 6))
        pick = rng.integers(0, len(CELLS), n)  # with repeats: duplicate points
        points = CELLS[pick]
        centers = fast_kmeans_centers(points, k)
        assert centers.shape == (k, 2)
        if len(np.unique(points, axis=0)) <= k:  # fewer distinct points than k: repeated
            np.testing.assert_array_equal(centers, kmeans_centers(points, k))
        else:  # duplicates among more than k distinct points: a converged K-means
            np.testing.assert_allclose(_lloyd_fixed_points(points, centers), centers, atol=1e-12)
    # all points the same
    same = np.tile([[0.05, -0.1]], (7, 1))
    np.testing.assert_array_equal(fast_kmeans_centers(same, 3), kmeans_centers(same, 3))


def _lloyd_fixed_points(points: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """The means of the points nearest each center (a converged K-means returns its centers)."""
    labels = ((points[:, None] - centers[None]) ** 2).sum(-1).argmin(axis=1)
    return np.array([points[labels == j].mean(axis=0) if (labels == j).any() else centers[j]
                     for j in range(len(centers))])


def test_converged_and_at_least_as_good_as_scikit_learn_on_occupancy_maps():
    rng = np.random.default_rng(2)
    ratios = []
    for _ in range(200):
        k = int(rng.choice([1, 2, 3, 3, 3, 6]))
        points = _blob_map(rng, k)
        if len(points) <= k:
            continue
        fast = fast_kmeans_centers(points, k)
        np.testing.assert_allclose(_lloyd_fixed_points(points, fast), fast, atol=1e-12)
        ratios.append(_inertia(points, fast) / max(_inertia(points, kmeans_centers(points, k)), 1e-300))
    ratios = np.array(ratios)
    assert len(ratios) > 150
    assert np.mean(ratios <= 1 + 1e-9) >= 0.95  # as good as scikit-learn's on nearly every map
    assert np.mean(ratios < 1 - 1e-9) >= np.mean(ratios > 1 + 1e-9)  # better at least as often


@pytest.mark.parametrize("scenario", ["paper", "clutter"])
def test_localize_progress_reward_telescopes_to_the_answer(scenario):
    """The progress reward's K-means is the answer's: with K known, the episode's progress
    rewards sum to progress_weight x (cap - final error); the end info scores that answer."""
    env = gym.make("TactoFind/Localize-v1", fidelity="kinematic", scenario=scenario)
    base = env.unwrapped
    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        progress = 0.0
        for _ in range(60):  # probe 60 random cells, then answer
            action = int(rng.choice(np.flatnonzero(base.action_masks()[:base.grid.num_cells])))
            _, _, terminated, truncated, info = env.step(action)
            progress += info["reward_progress"]
            assert not (terminated or truncated)
        k = base.num_objects
        done = base.action_layout.encode("done", *(() if base.settings.known_num_objects else (k - 1,)))
        _, _, terminated, _, info = env.step(done)
        assert terminated
        progress += info["reward_progress"]
        predicted = fast_kmeans_centers(base.grid.centers[base.map.occupied], k)
        np.testing.assert_array_equal(info["predicted_centers"], predicted)
        scores = localization_metrics(predicted, base.world.object_positions())
        assert info["center_error"] == scores["center_error"]
        assert info["is_success"] == scores["is_success"]
        assert progress == pytest.approx(
            base.progress_weight * (LOSS_CAP - min(scores["center_error"], LOSS_CAP)), abs=1e-9)
    env.close()
