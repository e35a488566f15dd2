"""benchmarks/twin.py keeps every finished scene, so a stopped run resumes where it was."""

from __future__ import annotations

from benchmark_script import load_benchmark


def _twin():
    return load_benchmark("twin")


def test_partial_records_resume_per_object_set_and_skip_cut_lines_and_errors(tmp_path):
    twin = _twin()
    path = tmp_path / "twin.partial.jsonl"
    twin.append_partial(path, {"seed": 1, "scenario": "paper", "commit": "abc"}, None)
    twin.append_partial(path, {"seed": 2, "scenario": "paper", "error": "boom"}, None)
    twin.append_partial(path, {"seed": 3, "scenario": "ideal"}, "primitives")
    with path.open("a") as f:
        f.write('{"object_set": null, "record": {"seed": 4')  # killed mid-write
    got = twin.load_partial(path, None)
    assert [(r["seed"], r["scenario"], r["commit"]) for r in got] == [(1, "paper", "abc")]
    assert [r["seed"] for r in twin.load_partial(path, "primitives")] == [3]
    assert twin.load_partial(path, None, fresh=True) == [] and not path.exists()
