"""tactofind.bench.tap_budget: the answer after a share of the taps, per tapping order."""

from __future__ import annotations

import pytest

from tactofind.bench import tap_budget


def test_the_answer_is_read_after_the_share_of_the_full_taps():
    budget = tap_budget
    answers = [4, 4, 1, 1, 2]  # before any tap, then after each of 4 taps
    assert budget.hit_at(answers, 4, full=4, fraction=0.2)  # 0 taps: the first answer
    assert budget.hit_at(answers, 1, full=4, fraction=0.6)  # 2 taps
    assert budget.hit_at(answers, 2, full=4, fraction=1.0)  # all of them
    assert not budget.hit_at(answers, 2, full=4, fraction=0.8)


def test_an_episode_in_order_taps_every_candidate_until_each_is_finished():
    budget = tap_budget
    env = budget.make_env("kinematic")
    answers, target = budget.episode(env, 650_000, "in order")
    assert 0 <= target < env.unwrapped.num_objects
    assert len(answers) > 20  # every candidate tapped up its levels
    assert not env.action_masks()[: env.unwrapped.num_objects].any()  # all finished
    env.close()


def test_bad_episode_count_names_the_option(tmp_path):
    with pytest.raises(SystemExit):
        tap_budget.main(["--episodes", "0", "--out", str(tmp_path / "x.md")])
    assert not (tmp_path / "x.md").exists()
