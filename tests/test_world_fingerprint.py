"""The world fingerprint names the code and data that decide results, and the published tables
say which of their rows were measured in another world."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from tactofind.bench import readme_results
from tactofind.bench.world_fingerprint import (
    WORLD_PATHS,
    is_reproducible,
    stale_rows,
    world_fingerprint,
)

ROOT = Path(__file__).resolve().parents[1]


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=repo,
                   check=True, capture_output=True)


@pytest.fixture
def repo(tmp_path):
    for path in (*WORLD_PATHS, "docs"):
        (tmp_path / path).mkdir()
        (tmp_path / path / "a.txt").write_text(path)
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-q", "-m", "first")
    return tmp_path


def test_a_docs_commit_keeps_the_world_and_a_code_change_makes_a_new_one(repo):
    first = world_fingerprint(repo)
    assert re.fullmatch(r"[0-9a-f]{12}", first) and is_reproducible(first)
    (repo / "docs" / "a.txt").write_text("reworded")
    _git(repo, "commit", "-q", "-am", "docs")
    assert world_fingerprint(repo) == first
    (repo / "xml" / "a.txt").write_text("a stiffer servo")
    dirty = world_fingerprint(repo)
    assert dirty == first + "+dirty" and not is_reproducible(dirty)
    _git(repo, "commit", "-q", "-am", "model")
    assert world_fingerprint(repo) not in (first, dirty)
    (repo / "meshes" / "new.obj").write_text("v 0 0 0")  # a new, uncommitted object file
    assert world_fingerprint(repo).endswith("+dirty")


def test_outside_a_checkout_the_world_is_unknown(tmp_path):
    assert world_fingerprint(tmp_path) == "unknown" and not is_reproducible("unknown")


def test_stale_rows_names_the_rows_of_another_world(tmp_path):
    records = {"a|1": {"row": "a", "seed": 1, "world": "w1"},
               "a|2": {"row": "a", "seed": 2, "world": "w1"},
               "b|1": {"row": "b", "seed": 1, "world": "w1"},
               "b|2": {"row": "b", "seed": 2, "world": "w0"},
               "c|1": {"row": "c", "seed": 1}}
    (tmp_path / "t.json").write_text(json.dumps({"table": "t", "records": records}))
    assert stale_rows(tmp_path, ("t", "missing"), "w1") == {
        "t": {"b": ["w0", "w1"], "c": ["unrecorded"]}}
    assert readme_results.row_is_stale(records, "b", "w1")
    assert not readme_results.row_is_stale(records, "a", "w1")


@pytest.mark.parametrize("page", ["README.md", "docs/results.md"])
def test_the_published_tables_mark_every_row_of_another_world(page):
    """Each results table names the world it was generated for, and a row is marked stale
    exactly when its records were measured in another world (records before fingerprints
    included), so a reader never takes a row of an earlier world for the shipped one's."""
    text = (ROOT / page).read_text()
    body = text.split(readme_results.START, 1)[1].split(readme_results.END, 1)[0]
    results = ROOT / "benchmarks" / "results"
    stated = re.search(r"Rows measured in world `([^`]+)`", body)
    world = stated.group(1) if stated else None
    assert world == readme_results.published_world(results)
    if world is None:
        assert "No row carries a world fingerprint yet" in body
    shown = {line.split(" | ")[0].lstrip("| "): line for line in body.splitlines()
             if line.startswith("| ")}
    checked = 0
    for label, table, rows, _, _ in readme_results.LINES:
        if label not in shown:
            continue
        rows = (rows,) if isinstance(rows, str) else rows
        stale = False
        for row in rows:
            source, name = (table, row) if isinstance(row, str) else row
            records, _ = readme_results.load(results, source)
            stale = stale or readme_results.row_is_stale(records, name, world)
        assert (readme_results.STALE_MARK in shown[label]) == stale, label
        checked += 1
    assert checked >= len(readme_results.HEADLINE)


def test_every_published_row_is_of_the_checked_out_world():
    """The published rows and the checked-out world: while the regeneration is under way (or
    after a change to the code, models, objects or weights that decide results) this names
    the stale rows as an expected failure; it passes once every row is of this world."""
    from tactofind.bench.cli import TABLES

    world = world_fingerprint()
    stale = stale_rows(ROOT / "benchmarks" / "results", TABLES, world)
    if stale:
        rows = [f"{table} / {row}" for table, of in stale.items() for row in of]
        pytest.xfail(f"{len(rows)} published rows were not measured in the checked-out world "
                     f"{world} (`python benchmarks/readme_results.py --check` lists them): "
                     + "; ".join(rows[:5]) + ("; ..." if len(rows) > 5 else ""))


def test_check_lists_the_stale_rows_and_fails_on_them(tmp_path, capsys):
    (tmp_path / "localization.json").write_text(json.dumps(
        {"table": "localization", "records": {"r|1": {"row": "r", "seed": 1, "world": "old"}}}))
    assert readme_results.main(["--results", str(tmp_path), "--check"]) == 1
    assert "stale: localization / r: measured in old" in capsys.readouterr().out
    (tmp_path / "localization.json").write_text(json.dumps(
        {"table": "localization",
         "records": {"r|1": {"row": "r", "seed": 1, "world": world_fingerprint()}}}))
    assert readme_results.main(["--results", str(tmp_path), "--check"]) == 0
