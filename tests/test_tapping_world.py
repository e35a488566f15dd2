"""tap_object builds the world its keywords ask for: the paper's by default, a scenario's when
named, the keywords over it, and the object count from the asset and its distractors."""

from __future__ import annotations

import math

import pytest

import tactofind_policies.tapping as tapping
from tactofind_envs.world.settings import WorldSettings


class _Built(Exception):
    def __init__(self, settings):
        self.settings = settings


@pytest.fixture
def built_settings(monkeypatch):
    """Call tap_object and return the WorldSettings it would simulate (no simulation)."""

    def capture(settings, assets):
        raise _Built(settings)

    monkeypatch.setattr(tapping, "PhysicsWorld", capture)

    def run(*distractors, **keywords):
        with pytest.raises(_Built) as built:
            tapping.tap_object("target", 0, distractors=distractors, **keywords)
        return built.value.settings

    return run


def test_default_is_the_paper_world_as_before(built_settings):
    assert built_settings() == WorldSettings(num_objects=1, friction=0.5, static_objects=False,
                                             sensor_noise=0.0)


def test_a_scenario_sets_the_world_and_keywords_override_it(built_settings):
    ideal = built_settings(scenario="ideal")
    assert (ideal.scenario, ideal.contact_latency, ideal.tip_friction) == ("ideal", 0.0, 1.0)
    assert ideal.force_guard == 2.0 and math.isinf(ideal.stop_deceleration)
    hard = built_settings("a", "b", "c", scenario="hard", friction=0.25)
    assert hard.num_objects == 4  # the asset and its distractors, not the scenario's 6
    assert hard.friction == 0.25 and hard.clustered and hard.poses == "any"
    assert hard.contact_miss_rate == 0.05 and hard.mass_range == (0.02, 0.1)


def test_an_unknown_scenario_is_named(built_settings):
    with pytest.raises(ValueError, match="scenario='busy' is not one of"):
        built_settings(scenario="busy")
