"""No task leaks an object's identity through the order of its candidates.

The committed pool is grouped by family. If a scene kept the pool's order, an agent that only
recognises the target's family from its reference taps could name the target's candidate
index without tapping a single candidate. The rule below gets the best any tap reader could
do (the target's true family) and learns, on one half of the resets, the most frequent target
index for each family; on the other half it must do no better than chance.
"""

from __future__ import annotations

from collections import Counter, defaultdict

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)

RESETS = 400


def _family_and_target(task: str, fidelity: str, resets: int):
    env = gym.make(f"TactoFind/{task}", fidelity=fidelity)
    pool_names = [a.name for a in env.unwrapped.world.pool]
    draws = []
    for seed in range(resets):
        env.reset(seed=seed)
        unwrapped = env.unwrapped
        names = [a.name for a in unwrapped.world.objects]
        families = [a.family for a in unwrapped.world.objects]
        draws.append((families[unwrapped.target_index], unwrapped.target_index, names))
    env.close()
    return draws, pool_names


def _family_rule_accuracy(draws) -> float:
    """Accuracy, on the second half, of 'the index most often holding this family's target'."""
    half = len(draws) // 2
    seen = defaultdict(Counter)
    for family, index, _ in draws[:half]:
        seen[family][index] += 1
    hits = [seen[family].most_common(1)[0][0] == index if seen[family] else False
            for family, index, _ in draws[half:]]
    return float(np.mean(hits))


@pytest.fixture(scope="module")
def identify_draws():
    return _family_and_target("Identify-v1", "kinematic", RESETS)


def test_family_rule_does_no_better_than_chance(identify_draws):
    draws, _ = identify_draws
    num_candidates = len(draws[0][2])
    chance = 1.0 / num_candidates
    accuracy = _family_rule_accuracy(draws)
    standard_error = np.sqrt(chance * (1 - chance) / (len(draws) // 2))
    assert accuracy <= chance + 3 * standard_error, (
        f"a rule knowing only the target's family names its index in {accuracy:.1%} of resets "
        f"(chance {chance:.0%}): candidate order carries identity")


def test_candidate_order_is_not_pool_order(identify_draws):
    draws, pool_names = identify_draws
    rank = {name: k for k, name in enumerate(pool_names)}
    in_pool_order = [names == sorted(names, key=rank.get) for _, _, names in draws]
    # 5 objects in a random order are in the pool's order once in 120 resets.
    assert np.mean(in_pool_order) < 0.05


def test_target_index_is_uniform(identify_draws):
    draws, _ = identify_draws
    counts = np.bincount([index for _, index, _ in draws], minlength=len(draws[0][2]))
    expected = len(draws) / len(counts)
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < 18.5, f"target index counts {counts.tolist()} (chi2 {chi2:.1f}, 4 dof, p<0.001)"


def test_physics_world_draws_the_same_order_as_the_twin():
    """Both backends draw objects with the one scene draw, so the twin's test covers physics."""
    physics, _ = _family_and_target("Identify-v1", "physics", 3)
    twin, _ = _family_and_target("Identify-v1", "kinematic", 3)
    assert [names for *_, names in physics] == [names for *_, names in twin]
