"""The world settings schema: declared once, validated, documented and shown from one field."""

from __future__ import annotations

import dataclasses
import inspect
import math
from pathlib import Path

import pytest

from tactofind_envs.base_env import WORLD_KEYWORDS, TactoFindEnv
from tactofind_envs.controllers import StopRule
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world.scenarios import SCENARIOS
from tactofind_envs.world.settings import (
    WorldSettings,
    scenario_table,
    setting,
    settings_page,
    settings_table,
)

DOCS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "world_settings.md"


def test_every_field_carries_its_spec_and_a_valid_default():
    for f in dataclasses.fields(WorldSettings):
        spec = f.metadata["spec"]
        assert spec.doc, f.name
        assert spec.check(f.name, f.default) == f.default or f.default is None


def test_scenarios_only_override_fields_and_each_validates():
    names = set(WorldSettings.keywords())
    for name, overrides in SCENARIOS.items():
        assert set(overrides) <= names, name
        settings = WorldSettings.from_keywords(name, {}, {"num_objects": 3})
        for key, value in overrides.items():
            assert getattr(settings, key) == value or (
                isinstance(value, float) and math.isinf(value)), (name, key)


def test_order_is_field_task_scenario_explicit():
    settings = WorldSettings.from_keywords("clutter", {"min_gap": 0.02}, {"num_objects": 5})
    assert settings.num_objects == 6  # the scenario beats the task's default
    assert settings.min_gap == 0.02  # the explicit keyword beats the scenario
    assert WorldSettings.from_keywords("paper", {}, {"num_objects": 5}).num_objects == 5
    assert WorldSettings.from_keywords("paper", {}, {}).friction == 0.5  # the field's default


def test_docs_page_is_generated_from_the_schema():
    assert DOCS_PAGE.read_text() == settings_page(), (
        "docs/world_settings.md is stale: python -m tactofind_envs.world.settings > "
        "docs/world_settings.md")


def test_base_env_docstring_shows_the_generated_tables():
    doc = inspect.cleandoc(TactoFindEnv.__doc__)
    assert settings_table() in doc
    assert scenario_table() in doc
    assert "{settings_table}" not in doc and "{scenario_table}" not in doc


def test_every_setting_is_a_keyword_and_in_the_table():
    assert set(WORLD_KEYWORDS) == set(WorldSettings.keywords()) - {"scenario"}
    table = settings_table()
    for name in WorldSettings.keywords():
        assert f"| {name} |" in table


def test_stop_rule_has_no_defaults_of_its_own():
    with pytest.raises(TypeError):
        StopRule()
    settings = WorldSettings(force_guard=2.0, deflection_guard=0.04, contact_debounce=2)
    rule = StopRule.from_settings(settings)
    assert (rule.force_guard, rule.deflection_guard) == (2.0, 0.04)
    assert rule.stop_deceleration == settings.stop_deceleration
    assert rule.overtravel_budget == settings.overtravel_budget
    assert rule.stop_delay > settings.contact_latency  # latency plus the debounce's frame


@dataclasses.dataclass(frozen=True)
class _SettingsWithGripForce(WorldSettings):
    """The schema plus one field, as a contributor would add it."""

    grip_force_limit: float = setting(3.0, "most force a grasp may apply", unit="N",
                                      low=0.5, high=20.0)


class _LocalizeWithGripForce(LocalizeEnv):
    settings_class = _SettingsWithGripForce


def test_a_new_field_is_validated_documented_and_in_config():
    env = _LocalizeWithGripForce(grip_force_limit=4.0)
    try:
        assert env.unwrapped.config["grip_force_limit"] == 4.0
        assert env.settings.grip_force_limit == 4.0
    finally:
        env.close()
    with pytest.raises(ValueError, match="grip_force_limit"):
        _LocalizeWithGripForce(grip_force_limit=50.0)
    row = "| grip_force_limit | 3 | 0.5 <= x <= 20 | N | most force a grasp may apply |"
    assert row in settings_table(_SettingsWithGripForce)
    assert row in settings_page(_SettingsWithGripForce)
    with pytest.raises(TypeError, match="grip_force_limit"):
        LocalizeEnv(grip_force_limit=4.0)  # the stock schema does not know it


def test_unknown_keyword_in_pythons_wording():
    with pytest.raises(TypeError, match=r"got an unexpected keyword argument 'frameskip'"):
        LocalizeEnv(frameskip=10)
