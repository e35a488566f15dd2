"""`tactofind record`: episodes as a Minari dataset that minari.load_dataset reads back, with
the env spec, reference scores and code permalink; the warm start reads it."""

from __future__ import annotations

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from tactofind.cli import main  # noqa: E402
from tactofind_envs import TASK_IDS  # noqa: E402

LOCALIZE = next(task_id for task_id in TASK_IDS if "/Localize-" in task_id)
TWIN = ["--env-kwarg", "num_objects=1", "--env-kwarg", "fidelity=kinematic"]


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    """A dataset of two random episodes on the kinematic twin, written by the command line."""
    root = tmp_path_factory.mktemp("minari")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MINARI_DATASETS_PATH", str(root))
        assert main(["record", "--task", LOCALIZE, "--policy", "random", "--episodes", "2",
                     "--seed", "3", "--reference-episodes", "1", "--out", str(root), *TWIN]) == 0
        yield minari.load_dataset("tactofind/localize/random-v0")


def test_the_dataset_has_its_spec_scores_and_permalink(datasets):
    meta = datasets.storage.metadata
    assert datasets.total_episodes == 2
    assert datasets.spec.env_spec.id == LOCALIZE
    assert datasets.spec.env_spec.kwargs == {"control": "primitive", "num_objects": 1,
                                             "fidelity": "kinematic"}
    assert meta["ref_max_score"] > meta["ref_min_score"]  # scripted above random
    assert meta["code_permalink"].startswith("tactofind ") and "commit" in meta["code_permalink"]
    assert np.isfinite(minari.get_normalized_score(datasets, np.array([0.0]))).all()


def test_an_episode_replays_its_actions_to_its_return(datasets):
    env = datasets.recover_environment()
    for seed, episode in zip((3, 4), datasets.iterate_episodes(), strict=True):
        obs, _ = env.reset(seed=seed)
        assert np.array_equal(obs["probed"], episode.observations["probed"][0])
        rewards = [env.step(int(a))[1] for a in episode.actions]
        assert np.allclose(rewards, episode.rewards)
        assert episode.terminations[-1] or episode.truncations[-1]
        masks = episode.infos["action_masks"]
        assert masks.shape == (len(episode.actions) + 1, env.action_space.n)
        assert all(masks[t, a] for t, a in enumerate(episode.actions))  # random picks valid ones
    env.close()


def test_the_warm_start_reads_a_dataset(datasets):
    from sb3_contrib import MaskablePPO

    from tactofind_policies.rl.warm_start import behaviour_clone, minari_demonstrations

    data = minari_demonstrations(datasets, gamma=0.99)
    steps = sum(len(e.actions) for e in datasets.iterate_episodes())
    assert len(data.actions) == steps and data.masks.shape == (steps, data.masks.shape[1])
    assert data.returns[-1] == pytest.approx(next(iter(reversed(list(
        datasets.iterate_episodes())))).rewards[-1])
    env = datasets.recover_environment()
    model = MaskablePPO("MultiInputPolicy", env, n_steps=64, batch_size=64, seed=0)
    out = behaviour_clone(model, data, epochs=1)
    assert out["samples"] == steps and 0.0 <= out["agreement"] <= 1.0
    env.close()
