"""Identify and Grasp start from centers as the scripted localization leaves them."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind_envs.components import candidate_starts
from tactofind_envs.components.candidate_starts import candidate_centers, errors_for, measured_errors
from tactofind_envs.seeds import EVAL_SEED_START
from tactofind_envs.world.settings import WorldSettings


def test_the_default_start_is_the_measured_localization_and_ideal_keeps_noise():
    assert WorldSettings.from_keywords("assumed-real", {}, {}).candidate_start == "localization"
    assert WorldSettings.from_keywords("ideal", {}, {}).candidate_start == "noise"


def test_the_committed_errors_come_from_development_seeds_and_include_outliers():
    data = json.loads(candidate_starts.ERRORS_FILE.read_text())
    assert data["seeds"][1] < EVAL_SEED_START
    for count, vectors in measured_errors().items():
        assert len(vectors) >= 100 * count * 0.9  # about one vector per object and scene
        distances = np.linalg.norm(vectors, axis=1)
        assert distances.max() > 2 * np.median(distances)  # not a fitted Gaussian: a tail


def test_starts_are_true_centers_plus_measured_error_vectors():
    truth = np.array([[0.05, -0.02, 0.03], [-0.1, 0.08, 0.02], [0.0, 0.1, 0.04]])
    rng = np.random.default_rng(3)
    centers = candidate_centers(rng, truth, "localization", 0.016)
    table = errors_for(3)
    for offset in centers - truth[:, :2]:
        assert np.isclose(table, offset, atol=1e-12).all(axis=1).any()
    again = candidate_centers(np.random.default_rng(3), truth, "localization", 0.016)
    np.testing.assert_array_equal(centers, again)


def test_noise_start_is_isotropic_gaussian_of_the_stated_mean_distance():
    truth = np.zeros((20000, 3))
    centers = candidate_centers(np.random.default_rng(0), truth, "noise", 0.02)
    assert np.linalg.norm(centers, axis=1).mean() == pytest.approx(0.02, rel=0.02)


def test_an_unmeasured_object_count_uses_the_nearest_measured_one():
    counts = sorted(measured_errors())
    assert errors_for(counts[-1] + 3) is measured_errors()[counts[-1]]
    assert errors_for(counts[0]) is measured_errors()[counts[0]]


def test_a_bad_start_names_the_setting_and_the_choices():
    with pytest.raises(ValueError, match="candidate_start.*localization.*noise"):
        gym.make("TactoFind/Identify-v1", candidate_start="localised")


def test_a_noise_level_without_the_noise_start_is_refused():
    """candidate_center_noise alone would be ignored by the default start: an error says so."""
    with pytest.raises(ValueError, match="candidate_center_noise.*candidate_start='noise'"):
        gym.make("TactoFind/Grasp-v1", candidate_center_noise=0.0)
    env = gym.make("TactoFind/Grasp-v1", candidate_start="noise", candidate_center_noise=0.0)
    env.reset(seed=0)
    truth = env.unwrapped.world.initial_object_positions[0, :2]
    np.testing.assert_allclose(env.unwrapped.check.center, truth, atol=1e-12)
    env.close()


def test_a_missing_errors_file_says_how_to_regenerate_it(tmp_path, monkeypatch):
    monkeypatch.setattr(candidate_starts, "ERRORS_FILE", tmp_path / "localization_errors.json")
    candidate_starts.measured_errors.cache_clear()
    try:
        with pytest.raises(RuntimeError, match="localization_errors.json.*reinstall.*"
                           "benchmarks/results/localization_errors.md"):
            measured_errors()
    finally:
        candidate_starts.measured_errors.cache_clear()


@pytest.mark.parametrize("task", ["Identify", "Grasp"])
def test_the_tasks_start_from_drawn_localization_errors(task):
    env = gym.make(f"TactoFind/{task}-v1")
    obs, _ = env.reset(seed=11)
    world = env.unwrapped.world
    truth = world.initial_object_positions[:, :2]
    if task == "Identify":
        offsets = obs["candidate_centers"].reshape(-1, 2) - truth
    else:
        offsets = (env.unwrapped.check.center[:2] - truth[0])[None]
    table = errors_for(env.unwrapped.num_objects)
    for offset in offsets:
        assert np.isclose(table, offset, atol=1e-6).all(axis=1).any()
    env.close()
