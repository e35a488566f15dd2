"""`tactofind bench replay`: recorded scenes re-run at this commit show which rows still hold."""

from __future__ import annotations

import json
import types

import pytest

from tactofind.bench import grasp
from tactofind.bench.replay import render, replay_seeds, replay_table, verdict
from tactofind.bench.runner import run_table
from tactofind.cli import main
from tactofind.jobs import make_pool

ROWS = {"a": 1, "b": 2}


def fake_units(scenes, seed_start, rows=None):
    return [{"row": row, "seed": s} for s in range(seed_start, seed_start + scenes)
            for row in ROWS if not rows or row in rows]


def fake_run(unit):
    return {"row": unit["row"], "seed": unit["seed"], "is_success": unit["seed"] % 3 == 0,
            "error": 0.01 * unit["seed"] * ROWS[unit["row"]], "wall": 0.0}


FAKE = types.SimpleNamespace(NAME="fake", CONFIG={"env": "X"}, ROWS=ROWS, units=fake_units,
                             run_unit=fake_run, render=lambda records, units: ["# fake"])


def recorded(tmp_path, scenes=6):
    with make_pool("local", 1) as pool:
        run_table(FAKE, scenes, 100, pool, tmp_path, progress=False)
    return tmp_path / "fake.json"


def test_seeds_spread_from_first_to_last():
    assert replay_seeds([5, 1, 3, 9, 7], 3) == [1, 5, 9]
    assert replay_seeds([4, 2], 5) == [2, 4]


def test_unchanged_rows_hold_and_a_changed_record_is_named(tmp_path):
    path = recorded(tmp_path)
    data = json.loads(path.read_text())
    data["records"]["b|105"]["error"] = 99.0  # as if row b had been measured on other behaviour
    path.write_text(json.dumps(data))
    with make_pool("local", 1) as pool:
        results = replay_table(FAKE, path, 6, pool)
    by_row = {e["row"]: e for e in results}
    assert (by_row["a"]["replayed"], by_row["a"]["identical"], verdict(by_row["a"])) == (6, 6, "identical")
    assert (by_row["b"]["identical"], verdict(by_row["b"])) == (5, "changed: re-measure")
    assert by_row["b"]["differences"] == ["seed 105: error: 99.0 -> 2.1"]
    assert "| fake | b | 6 | 6 | 5 | 0 |" in "\n".join(render({"fake": results}))


def test_float_rounding_alone_is_told_apart_from_a_changed_outcome(tmp_path):
    path = recorded(tmp_path, scenes=2)
    data = json.loads(path.read_text())
    data["records"]["a|101"]["error"] *= 1 + 1e-9  # another summation order
    data["records"]["b|101"]["is_success"] = True  # another outcome
    path.write_text(json.dumps(data))
    with make_pool("local", 1) as pool:
        by_row = {e["row"]: e for e in replay_table(FAKE, path, 2, pool)}
    assert (by_row["a"]["identical"], by_row["a"]["drift"]) == (1, 1)
    assert verdict(by_row["a"]).startswith("identical but for float rounding")
    assert (by_row["b"]["drift"], verdict(by_row["b"])) == (0, "changed: re-measure")


def test_fields_records_gained_since_are_listed_not_compared(tmp_path):
    path = recorded(tmp_path, scenes=2)
    data = json.loads(path.read_text())
    for record in data["records"].values():
        del record["error"]  # as if records had no such field when they were measured
    path.write_text(json.dumps(data))
    with make_pool("local", 1) as pool:
        results = replay_table(FAKE, path, 2, pool)
    assert all(verdict(e) == "identical" and e["added"] == ["error"] for e in results)
    assert "- fake, a: error" in "\n".join(render({"fake": results}))


def test_a_retired_row_cannot_hold(tmp_path):
    path = recorded(tmp_path, scenes=2)
    data = json.loads(path.read_text())
    data["records"]["gone|100"] = {**data["records"]["a|100"], "row": "gone"}
    path.write_text(json.dumps(data))
    with make_pool("local", 1) as pool:
        gone = [e for e in replay_table(FAKE, path, 2, pool) if e["row"] == "gone"][0]
    assert (gone["replayed"], verdict(gone)) == (0, "no longer a row of the table")


def test_records_of_another_table_configuration_are_refused(tmp_path):
    path = recorded(tmp_path, scenes=1)
    data = json.loads(path.read_text())
    data["config"]["env"] = "Y"
    path.write_text(json.dumps(data))
    with make_pool("local", 1) as pool, pytest.raises(ValueError, match="fake.json.*env"):
        replay_table(FAKE, path, 1, pool)


def test_a_real_scene_replays_identically(tmp_path):
    with make_pool("local", 1) as pool:
        run_table(grasp, 1, 1_000_000, pool, tmp_path, progress=False, rows=(grasp.MAIN_ROW,))
        (entry,) = replay_table(grasp, tmp_path / "grasp.json", 1, pool)
    assert (entry["replayed"], entry["identical"], verdict(entry)) == (1, 1, "identical")


def test_cli_names_missing_records_and_records_it_cannot_replay(tmp_path, capsys):
    assert main(["bench", "replay", "--only", "grasp", "--records", str(tmp_path)]) == 2
    assert "grasp.json not found" in capsys.readouterr().err
    (tmp_path / "grasp.json").write_text(json.dumps({"table": "grasp", "config": {}, "records": {}}))
    assert main(["bench", "replay", "--only", "grasp", "--records", str(tmp_path)]) == 2
    assert "grasp.json: its records were run with another configuration" in capsys.readouterr().err
    assert main(["bench", "replay", "--per-row", "0", "--records", str(tmp_path)]) == 2
