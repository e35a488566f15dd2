"""`tactofind bench tables`: the same seeds give the same per-scene records on the local pool
and on Ray; every table runs end to end and writes NAME.md beside NAME.json."""

from __future__ import annotations

import json

import pytest

from tactofind.bench import localization
from tactofind.bench.cli import ALL_TABLES, TABLES, table_module
from tactofind.bench.records import without_timing
from tactofind.bench.runner import run_table
from tactofind.bench.stats import mean_se
from tactofind.cli import build_parser, main
from tactofind.jobs import make_pool

ROW = "ours, 1 object"


def test_cli_parses_bench_tables():
    args = build_parser().parse_args(["bench", "tables", "--only", "encoder", "retrieval",
                                      "--scenes", "4", "--seed-start", "7", "--backend", "ray",
                                      "--address", "auto", "--out", "x"])
    assert (args.only, args.scenes, args.seed_start, args.backend, args.address, args.out) == \
        (["encoder", "retrieval"], 4, 7, "ray", "auto", "x")
    args = build_parser().parse_args(["bench", "tables"])
    assert args.only == list(TABLES) and args.backend == "local" and args.seed_start == 1_000_000


def test_units_are_row_seed_pairs():
    for name in TABLES:
        units = table_module(name).units(3, 50)
        assert {u["seed"] for u in units} == {50, 51, 52}
        assert len({(u["row"], u["seed"]) for u in units}) == len(units)
        first = next(iter(table_module(name).ROWS))  # every table takes --rows
        assert {u["row"] for u in table_module(name).units(2, 50, rows=(first,))} == {first}


def test_mean_se_is_scipy_sem():
    mean, se = mean_se([1.0, 2.0, 3.0, float("nan")])
    assert mean == 2.0 and se == pytest.approx(1 / 3**0.5)
    assert all(v != v for v in mean_se([]))  # NaN, NaN
    assert mean_se([5.0])[0] == 5.0


def test_four_scenes_local_and_ray_give_identical_records(tmp_path):
    pytest.importorskip("ray")
    kwargs = dict(progress=False, rows=(ROW,))
    with make_pool("local", 2) as pool:
        local = run_table(localization, 4, 1_000_000, pool, tmp_path / "local", **kwargs)
    with make_pool("ray", 2) as pool:
        remote = run_table(localization, 4, 1_000_000, pool, tmp_path / "ray", **kwargs)
    assert len(local["records"]) == 4
    assert [without_timing(r) for r in local["records"]] == \
        [without_timing(r) for r in remote["records"]]
    records = json.loads((tmp_path / "ray" / "localization.json").read_text())["records"]
    assert all({"seed", "is_success", "center_error", "displacement"} <= set(r)
               for r in records.values())
    assert "Ray" in (tmp_path / "ray" / "localization.md").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("name", TABLES)
def test_every_table_runs_from_the_command_line(tmp_path, name):
    assert main(["bench", "tables", "--only", name, "--scenes", "1", "--workers", "2",
                 "--out", str(tmp_path), "--no-progress"]) == 0
    data = json.loads((tmp_path / f"{name}.json").read_text())
    assert data["records"] and all("is_success" in r for r in data["records"].values())
    assert "- commit:" in (tmp_path / f"{name}.md").read_text()


def test_readme_results_table_is_the_scripts_output(tmp_path):
    """README's headline table and docs/results.md's full one are generated from
    benchmarks/results, never typed: rerunning the script on copies changes nothing."""
    from pathlib import Path

    from tactofind.bench import readme_results

    root = Path(__file__).resolve().parents[1]
    readme, docs = tmp_path / "README.md", tmp_path / "results.md"
    readme.write_text((root / "README.md").read_text())
    docs.write_text((root / "docs" / "results.md").read_text())
    assert readme_results.main(["--results", str(root / "benchmarks" / "results"), "--readme",
                                str(readme), "--docs", str(docs)]) == 0
    assert readme.read_text() == (root / "README.md").read_text(), \
        "README's results table differs from `python benchmarks/readme_results.py`"
    assert docs.read_text() == (root / "docs" / "results.md").read_text(), \
        "docs/results.md's table differs from `python benchmarks/readme_results.py`"
    table = [line for line in docs.read_text().splitlines() if line.startswith("| ")]
    headline = [line for line in readme.read_text().splitlines() if line.startswith("| ")]
    assert len(headline) < len(table)


def test_encoder_trial_among_distractors_scores_every_embedder():
    """The encoder table's crowded row: one trial of five val candidates, each tapped among
    two other val objects, scored by the shipped encoder and the baseline alike."""
    from tactofind.bench import encoder

    record = encoder.run_unit({"row": "ours, each tapped among 2 distractors", "seed": 650_000,
                               "weights": {}})
    assert len(record["candidates"]) == 5 and record["target"] in record["candidates"]
    for key in ("is_success", "is_success_3", "baseline_is_success", "baseline_is_success_3"):
        assert isinstance(record[key], bool)
    assert record["contacts"] > 5 and record["displacement"] >= 0


def test_encoder_table_shows_a_dash_where_a_row_was_not_measured_with_an_embedder():
    """Rows re-measured with new shipped weights sit beside rows kept under the old weights'
    name: each embedder gets its columns, and a row without it reads "-" there."""
    from tactofind.bench import encoder

    def record(row, seed, **scores):
        base = {"row": row, "seed": seed, "contacts": 10.0, "displacement": 0.01,
                "target": ("cup_val_01", "superquadric_val_02")[seed]}
        return {**base, **{k: v for name, ok in scores.items()
                           for k, v in ((f"{name}is_success", ok), (f"{name}is_success_3", ok))}}

    records = [record("ours", 0, **{"": True, "old_": False, "baseline_": True}),
               record("ours", 1, **{"": False, "old_": False, "baseline_": True}),
               record("noisy sensors", 0, **{"old_": True, "baseline_": False})]
    lines = encoder.render(records, [])
    header = next(line for line in lines if line.startswith("| tapping"))
    assert "shipped encoder, 5 objects" in header and "old, 5 objects" in header
    ours = next(line for line in lines if line.startswith("| ours |"))
    noisy = next(line for line in lines if line.startswith("| noisy sensors |"))
    assert ours.split(" | ")[1].startswith("50.0") and ours.split(" | ")[3].startswith("0.0")
    assert noisy.split(" | ")[1:3] == ["-", "-"] and noisy.split(" | ")[3].startswith("100.0")
    # The main row per target family, by the shipped encoder (5 candidates)
    assert "| cup | 100.0 % [20.7, 100.0] | 1 |" in lines
    assert "| superquadric | 0.0 % [0.0, 79.3] | 1 |" in lines


@pytest.mark.parametrize("name", ALL_TABLES)
def test_committed_table_rows_recompute_from_their_records(name):
    """Every row of a committed results table is what its per-scene records give: the table's
    render of benchmarks/results/NAME.json reproduces NAME.md's table lines."""
    from pathlib import Path

    from tactofind.bench.records import scored

    results = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    records = list(json.loads((results / f"{name}.json").read_text())["records"].values())
    records.sort(key=lambda r: (r["row"], r["seed"]))
    rendered = [line for line in table_module(name).render(scored(records), [])
                if line.startswith("|")]
    committed = [line for line in (results / f"{name}.md").read_text().splitlines()
                 if line.startswith("|")]
    assert rendered and rendered == committed


def test_rendering_keeps_the_machine_the_records_were_measured_on(tmp_path):
    # records carry no machine: a re-render keeps the machine line of the run's report
    import shutil
    from pathlib import Path

    from tactofind.bench.runner import render_table

    results = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    shutil.copy(results / "localization.json", tmp_path / "localization.json")
    (tmp_path / "localization.md").write_text("# old\n\n- machine: lab (x86_64, Z80, Linux, 64 CPUs)\n")
    render_table(localization, tmp_path)
    lines = (tmp_path / "localization.md").read_text().splitlines()
    assert [line for line in lines if line.startswith("- machine:")] == [
        "- machine: lab (x86_64, Z80, Linux, 64 CPUs)"]
    assert any(line.startswith("| ours, 1 object |") for line in lines)
    # rendered as the task the records were run on (test_records_of_a_retired_task_version_
    # render_as_themselves covers records of a retired version)
    env = json.loads((results / "localization.json").read_text())["config"]["env"]
    assert f"- task: `{env}`" in lines


def test_records_of_a_retired_task_version_render_as_themselves(tmp_path):
    from tactofind.bench.records import RecordStore
    from tactofind.bench.runner import recorded_config, table_config

    current = table_config(localization, {})
    assert current["env"] == "TactoFind/Localize-v1"
    old = {**current, "env": "TactoFind/Localize-v0"}
    store = RecordStore(tmp_path / "localization.json", localization.NAME, old)
    store.add("k", {"row": "ours, 1 object", "seed": 1_000_000})
    store.save()
    path = [tmp_path / "localization.json"]
    assert recorded_config(localization, path, current) == old
    # another configuration (not only the version) is not taken for it
    other = {**current, "object_split": "val"}
    assert recorded_config(localization, path, other) == other


# -- failed scenes (issue 40, item 4) ----------------------------------------------------------
def test_a_scene_that_diverged_is_a_failure_in_every_table():
    from tactofind.bench import encoder, grasp, interaction, localization, retrieval
    from tactofind.bench.records import scored

    for table, extra in ((localization, {"center_error": 0.01, "families": ["a"],
                                         "object_errors": [0.01]}),
                         (interaction, {"successful_taps": 10, "matcher": "M"}),
                         (retrieval, {"localized": True, "identified": True, "center_error": 0.01,
                                      "localized_and_identified": True, "grasped_index": 0,
                                      "target_index": 0, "successful_taps": 9, "probes": 20}),
                         (grasp, {"caged": True, "surface_tilt": 0.0, "mu": 0.5})):
        row = next(iter(table.ROWS))
        good = {"row": row, "seed": 1_000_000, "is_success": True, "wall": 1.0,
                "displacement": 0.01, "max_displacement": 0.02, "tipped": 0,
                "family": "f", "steps": 3, **extra}
        bad = {"row": row, "seed": 1_000_001, "physics_error": "mjWARN_BADQACC", "cpu": 0.1}
        text = "\n".join(table.render(scored([good, bad]), []))
        assert "2 (1 diverged, counted as failed)" in text, table.NAME
        assert "± 0.0" not in text and "50.0 % [" in text, table.NAME
    assert encoder  # rendered by its own test; the cell is scene_count too


def test_a_step_that_diverges_makes_a_failed_record_not_a_key_error(monkeypatch):
    from tactofind.bench import interaction, runner

    monkeypatch.setattr(runner, "run_episode", lambda env, policy, seed: (
        {"physics_error": "non-finite state at t=0.100s", "is_success": False}, 4))
    record = runner.Timed(interaction.run_unit)({"row": interaction.MAIN_ROW, "seed": 5})
    assert record["physics_error"].startswith("non-finite") and record["seed"] == 5


# -- intervals (issue 40, item 8) --------------------------------------------------------------
def test_rates_carry_wilson_intervals_and_never_plus_minus_zero():
    from scipy.stats import binomtest

    from tactofind.bench.stats import fmt_mean_se, wilson

    ci = binomtest(7, 10).proportion_ci(0.95, method="wilson")
    assert wilson(7, 10) == pytest.approx((ci.low, ci.high))
    assert fmt_mean_se([True] * 40, 100, 1, "%") == "100.0 % [91.2, 100.0]"
    assert fmt_mean_se([False] * 40, 100, 1, "%").startswith("0.0 % [0.0, 8.8]")
    assert fmt_mean_se([81.0] * 5, 1, 1) == "81.0"  # constant: no interval to show
    assert fmt_mean_se([1.0, 1.001, 0.999], 1, 1) == "1.0 ± <0.1"
    assert "±" in fmt_mean_se([1.0, 2.0, 4.0], 1, 1)


def test_no_committed_table_prints_plus_minus_zero():
    from pathlib import Path

    results = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    for name in ALL_TABLES:
        text = (results / f"{name}.md").read_text()
        ours = [line.rsplit("|", 2)[0] if "paper" in line else line
                for line in text.splitlines() if line.startswith("|")]
        assert not any("± 0.0 " in line or "± 0.00 " in line for line in ours), name
