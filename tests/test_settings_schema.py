"""The world settings schema: declared once, validated, documented and shown from one field."""

from __future__ import annotations

import dataclasses
import inspect
import math
from pathlib import Path

import gymnasium as gym
import pytest

import tactofind_envs  # noqa: F401  (registers the ids)
from tactofind_envs.base_env import WORLD_KEYWORDS, TactoFindEnv
from tactofind_envs.tasks.localize import LocalizeEnv
from tactofind_envs.world import scenarios
from tactofind_envs.world.controllers import StopRule
from tactofind_envs.world.scenarios import DEFAULT_SCENARIO, SCENARIO_ALIASES, SCENARIOS
from tactofind_envs.world.settings import (
    ASSUMED,
    PAPER,
    SOURCES,
    WorldSettings,
    scenario_table,
    setting,
    settings_page,
    settings_table,
    sources_table,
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
    assert WorldSettings.from_keywords(DEFAULT_SCENARIO, {}, {"num_objects": 5}).num_objects == 5
    assert WorldSettings.from_keywords(DEFAULT_SCENARIO, {}, {}).friction == 0.5  # the field's


def test_every_setting_says_whether_the_paper_states_it_or_we_assume_it():
    for f in dataclasses.fields(WorldSettings):
        spec = f.metadata["spec"]
        assert spec.source in SOURCES, f.name
        assert len(spec.basis) > 20, f.name  # the quote or the reason, not a placeholder
        if spec.source == PAPER:  # a quoted sentence of the paper
            assert spec.basis.count('"') >= 2, f.name
    table = sources_table()
    for f in dataclasses.fields(WorldSettings):
        spec = f.metadata["spec"]
        assert f"| {f.name} | " in table and f"| {spec.source} | {spec.basis} |" in table, f.name
    # what the paper states none of is labelled ours
    for name in ("contact_latency", "stop_deceleration", "overtravel_budget", "min_gap",
                 "integrator", "scenario"):
        assert WorldSettings.__dataclass_fields__[name].metadata["spec"].source == ASSUMED, name


def test_the_sources_table_is_in_the_scenario_docstring_and_the_docs():
    doc = inspect.cleandoc(scenarios.__doc__)
    assert sources_table() in doc and "{sources_table}" not in doc
    assert sources_table() in DOCS_PAGE.read_text()
    assert "not the\npaper's simulated world" in doc and "PyBullet" in doc


@pytest.mark.parametrize("alias", sorted(SCENARIO_ALIASES))
def test_an_old_scenario_name_gives_the_same_world_under_its_new_name(alias):
    name = SCENARIO_ALIASES[alias]
    assert WorldSettings.from_keywords(alias, {}, {}) == WorldSettings.from_keywords(name, {}, {})
    assert WorldSettings(scenario=alias).scenario == name
    old = gym.make("TactoFind/Localize-v1", scenario=alias, object_set="primitives")
    new = gym.make("TactoFind/Localize-v1", scenario=name, object_set="primitives")
    try:
        assert dict(old.unwrapped.config) == dict(new.unwrapped.config)
        assert old.unwrapped.config["scenario"] == name  # the canonical name is reported
    finally:
        old.close()
        new.close()
    with pytest.raises(ValueError, match=alias):  # an unknown name lists the aliases too
        WorldSettings(scenario="easy")
    assert alias not in SCENARIOS and DEFAULT_SCENARIO in SCENARIOS
    assert WorldSettings().scenario == DEFAULT_SCENARIO


def test_the_scenario_table_gives_every_row_its_unit():
    table = scenario_table().splitlines()
    assert table[0].startswith("| setting | unit | default |")
    row = next(r for r in table if r.startswith("| candidate_center_noise |"))
    assert row.startswith("| candidate_center_noise | m | 0.016 | 0.01253 |")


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
