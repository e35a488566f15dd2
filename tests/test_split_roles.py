"""One role per object split: ``train`` trains, ``val`` selects, ``test`` is published."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from tactofind.bench.cli import TABLES
from tactofind.bench.runner import _write_markdown, split_line
from tactofind_envs.objects import SPLIT_ROLES, SPLITS

ROOT = Path(__file__).resolve().parents[1]


def test_every_split_has_one_stated_role():
    assert set(SPLIT_ROLES) == set(SPLITS)
    assert SPLIT_ROLES["test"].startswith("publishes")
    assert SPLIT_ROLES["val"].startswith("selects") and SPLIT_ROLES["train"].startswith("trains")


@pytest.mark.parametrize("name", TABLES)
def test_no_published_table_scores_on_the_selection_split(name):
    """Every paper table that draws objects scores them on ``test``; ``val`` is for tuning."""
    config = importlib.import_module(f"tactofind.bench.{name}").CONFIG
    assert config.get("object_split", "test") == "test", (
        f"tactofind/bench/{name}.py scores on {config['object_split']!r}: published tables "
        "score on 'test' ('val' selects)")


def test_the_tuned_settings_say_they_were_chosen_on_val():
    """The ablation settings are chosen on development seeds of the selection split."""
    text = (ROOT / "tactofind" / "bench" / "ablations.py").read_text()
    assert "val split" in text and "test" not in text.split('"""', 2)[2]


def test_a_results_file_states_its_split_and_role(tmp_path):
    class Table:
        NAME = "demo"

        @staticmethod
        def render(records, units):
            return ["# demo"]

    path = _write_markdown(Table, tmp_path, [], [], "1000000..1000001 per row", 0.0, "1 process",
                           "", config={"object_split": "test"})
    assert split_line({"object_split": "test"})[0] in path.read_text().splitlines()
    assert "publishes" in split_line({"object_split": "test"})[0]
    assert split_line({}) == []


def test_the_docs_state_the_roles():
    text = (ROOT / "docs" / "objects.md").read_text()
    for split in SPLITS:
        assert f"`{split}`" in text
    assert "published" in text and "selects" in text
