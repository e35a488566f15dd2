"""benchmarks/physics_agreement.py: rows pin the candidate start they measured, a run takes only
the rows asked for and stamps each record with its commit, and the summary says which commit
made which rows."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "physics_agreement.py"


@pytest.fixture(scope="module")
def agreement():
    spec = importlib.util.spec_from_file_location("physics_agreement", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rows_measured_before_the_localization_start_pin_the_noise_start(agreement):
    spec = {row: keywords for row, _, keywords, _ in agreement.ROWS}
    assert spec["Identify-v0"]["candidate_start"] == "noise"
    assert spec["Grasp-v0"]["candidate_start"] == "noise"
    assert "candidate_start" not in spec["Identify-v1, localization start"]  # the default
    assert "candidate_start" not in spec["Grasp-v1, localization start"]


def test_a_run_takes_only_its_rows_and_names_its_commit(agreement, monkeypatch, tmp_path):
    calls = []

    def fake_episode(task, keywords, seed, error_key, nudge=0.0):
        calls.append((task, keywords, seed))
        return {"seed": seed, "is_success": True, "displacement": 0.0, "error": None,
                "wall": 0.0, "trace": [], "moved": []}

    monkeypatch.setattr(agreement, "episode", fake_episode)
    path = tmp_path / "records.jsonl"
    agreement.run("fast_forward", True, 2, path, seed_start=7,
                  rows=("Grasp-v1, localization start",))
    agreement.run("fast_forward", True, 2, path, seed_start=7,
                  rows=("Grasp-v1, localization start",))  # resumes: nothing left to run
    assert [seed for *_, seed in calls] == [7, 8]
    assert all(task == "TactoFind/Grasp-v1" and keywords == {"fast_forward": True}
               for task, keywords, _ in calls)
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert {r["row"] for r in records} == {"Grasp-v1, localization start"}
    assert all(r["commit"] for r in records)


def test_the_summary_names_the_commits_of_each_row(agreement):
    old = {("Identify-v0", 1): {}, ("Identify-v0", 2): {}}  # written before records named one
    new = {("Grasp-v1, localization start", 1): {"commit": "bbb"}}
    off = {**old, **{k: {"commit": "aaa"} for k in new}}
    on = {**old, **new}
    text = agreement._made_at(off, on, "0ld")
    assert text == (" The records were made at 0ld (`Identify-v0`); aaa and bbb "
                    "(`Grasp-v1, localization start`).")
    assert agreement._made_at(old, old, "0ld") == " The records were made at 0ld."
    assert agreement._made_at(old, old, "") == ""
