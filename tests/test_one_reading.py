"""Every observation's contact and contact area come from one reading (issue 40, item 6).

A false contact reports an area as a real touch does, so it can only be told apart if an
observation mixes readings: ``contact`` from the reading that stopped a move and
``contact_area`` from a later one, where a real touch is still there and a false one is gone.
Per task and scenario, scripted episodes with false contacts on report zero-area contacts as
rarely as without them.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)

STEPS = {"Localize": 20, "Identify": 25, "Grasp": 5, "Retrieve": 30}  # scripted steps per episode
SEEDS = (500, 501)  # development seeds
# Grasp: one grasp per scene, and at 5 % false contacts per frame most closings stop short of
# the object, so a few scenes report no contact at all: ten scenes report some (measured: 2)
GRASP_SEEDS = tuple(range(500, 510))
FALSE_RATE = 0.05  # per frame and tip


def zero_area_share(task: str, scenario: str, false_contact_rate: float) -> tuple[int, int]:
    """(contacts reported with zero area, contacts reported) over scripted steps."""
    from tactofind_policies import scripted_policy

    zero = total = 0
    for seed in GRASP_SEEDS if task == "Grasp" else SEEDS:
        env = gym.make(f"TactoFind/{task}-v1", scenario=scenario,
                       false_contact_rate=false_contact_rate)
        try:
            policy = scripted_policy(env)
            obs, _ = env.reset(seed=seed)
            for _ in range(STEPS[task]):
                action, _ = policy.predict(obs)
                obs, _, terminated, truncated, _ = env.step(action)
                contact = obs["contact"] > 0
                total += int(contact.sum())
                zero += int((contact & (obs["contact_area"] == 0)).sum())
                if terminated or truncated:
                    break
        finally:
            env.close()
    return zero, total


SLOW = pytest.mark.slow
CASES = [pytest.param(task, scenario, marks=() if scenario == "assumed-real" else SLOW)
         for task in STEPS for scenario in ("assumed-real", "ideal", "clutter", "hard")]


@pytest.mark.parametrize(("task", "scenario"), CASES)
def test_false_contacts_report_zero_area_as_rarely_as_real_ones(task, scenario):
    zero_off, total_off = zero_area_share(task, scenario, 0.0)
    zero_on, total_on = zero_area_share(task, scenario, FALSE_RATE)
    assert total_on > 0
    share_off = zero_off / max(total_off, 1)
    share_on = zero_on / total_on
    # before the fix: 62 % at this rate in Identify (a false contact is gone a frame later)
    assert share_on <= share_off + 0.05, (zero_on, total_on, zero_off, total_off)


def test_the_area_is_the_contact_readings_own():
    from tactofind_envs.world.sensing import Reading

    env = gym.make("TactoFind/Localize-v1", false_contact_rate=0.05)
    try:
        env.reset(seed=500)
        sensing = env.unwrapped.world.bin_scene.sensing
        touch = Reading(1, np.array([True, False, True]), np.array([0.07, 0.0, 0.2]), None)
        later = Reading(2, np.zeros(3, bool), np.zeros(3), None)
        sensing._pending.extend([touch, later])
        sensing.delay, sensing._next_frame = 0, sensing.clock + 10**6  # no frame due now
        sensing.advance(0, None)  # both delivered: the latest reading has no contact
        obs = env.unwrapped.robot_observation(np.array([True, True, False]))
        np.testing.assert_allclose(obs["contact_area"], [0.07, 0.0, 0.0], rtol=1e-6)
    finally:
        env.close()
