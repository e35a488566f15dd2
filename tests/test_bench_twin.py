"""The twin agreement table is a table of the bench layer: its units, its resumable records,
a time budget, and its committed table rendered from its records."""

from __future__ import annotations

import json

from tactofind.bench import twin
from tactofind.bench.runner import run_table
from tactofind.jobs import make_pool


def test_units_interleave_the_scenarios_seed_by_seed():
    assert [(u["row"], u["seed"]) for u in twin.units(2, 5)] == \
        [("paper", 5), ("ideal", 5), ("paper", 6), ("ideal", 6)]
    assert {u["object_set"] for u in twin.units(1, 5, object_set="primitives")} == {"primitives"}
    assert [u["row"] for u in twin.units(1, 5, rows=("hard",))] == ["hard"]


def _fake_scene(unit: dict) -> dict:
    record = {"row": unit["row"], "seed": unit["seed"], "scenario": unit["row"],
              "scenario_applied": True, "cells_agree": 1.0, "tap_distance_mean": 0.001,
              "tap_distance_median": 0.001, "tap_slots_matched": 4, "tap_slots_one_only": 0,
              "tap_slots_within_2mm": 4, "tap_slots_any": 4}
    for task in ("localize", "identify", "retrieve"):
        for fidelity in ("physics", "kinematic"):
            record[f"{task}_{fidelity}_success"] = True
            record[f"{task}_{fidelity}_wall"] = 0.5
    return record


def test_a_run_stopped_by_its_budget_resumes_and_reports_complete_seeds(tmp_path, monkeypatch):
    monkeypatch.setattr(twin, "run_unit", _fake_scene)
    with make_pool("local", 1) as pool:
        first = run_table(twin, 3, 10, pool, tmp_path, progress=False, budget_s=0.0)
        assert first["ran"] == 1 and len(first["records"]) == 1
        text = (tmp_path / "twin.md").read_text()
        assert "0 scenes per scenario (of 3 requested" in text and "time budget ran out" in text
        again = run_table(twin, 3, 10, pool, tmp_path, progress=False)
    assert again["ran"] == 5 and len(again["records"]) == 6
    assert "3 scenes per scenario (of 3 requested; seeds 10..12" in (tmp_path / "twin.md").read_text()
    data = json.loads((tmp_path / "twin.json").read_text())
    assert data["config"]["table"] == "twin" and len(data["records"]) == 6
