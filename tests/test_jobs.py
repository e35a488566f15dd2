"""tactofind.jobs: the local pool and Ray give the same results, survive a killed worker, and
a table run resumes from the records already written."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from tactofind.bench.records import RecordStore, without_timing
from tactofind.bench.runner import run_table
from tactofind.jobs import LocalPool, make_pool

ROOT = Path(__file__).resolve().parents[1]


def square(x):
    return x * x


def kill_once(unit):
    """Kill this worker process the first time unit ``victim`` runs (a marker file remembers)."""
    marker = Path(unit["marker"])
    if unit["seed"] == unit["victim"] and not marker.exists():
        marker.write_text("killed")
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.05)
    return {"row": unit["row"], "seed": unit["seed"], "is_success": unit["seed"] % 2 == 0,
            "center_error": 0.01 * unit["seed"], "wall": 0.05}


def fake_table(tmp_path, victim=-1, fail_at=None, diverge_at=None):
    """A table module of cheap units; ``victim`` kills its worker once, ``fail_at`` raises,
    ``diverge_at`` raises the simulator's PhysicsError."""

    def units(scenes, seed_start):
        return [{"row": "r", "seed": s, "victim": victim, "marker": str(tmp_path / "marker"),
                 "fail_at": fail_at, "diverge_at": diverge_at}
                for s in range(seed_start, seed_start + scenes)]

    def render(records, units_):
        return [f"# fake: {len(records)} records",
                *(f"| {r['seed']} | {r['is_success']} |" for r in records)]

    return types.SimpleNamespace(NAME="fake", units=units, run_unit=unit_fn, render=render)


def unit_fn(unit):
    if unit["fail_at"] is not None and unit["seed"] == unit["fail_at"]:
        raise RuntimeError("stop here")
    if unit.get("diverge_at") == unit["seed"]:
        from tactofind_envs.world.controllers import PhysicsError

        raise PhysicsError("MuJoCo warning mjWARN_BADQACC at t=0.058s")
    return kill_once(unit)


def _ray_can_pickle_this_module():
    import ray.cloudpickle

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])


def test_import_needs_no_ray():
    code = "import tactofind.jobs, tactofind.bench.cli, sys; assert 'ray' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_libraries_never_import_the_application():
    for package in ("tactofind_envs", "tactofind_policies"):
        for path in (ROOT / package).rglob("*.py"):
            text = path.read_text()
            assert "from tactofind." not in text and "import tactofind\n" not in text \
                and "from tactofind import" not in text, path
            assert "benchmarks" not in text or "benchmarks/results" in text, path


@pytest.mark.parametrize("workers", [1, 2])
def test_local_pool_maps_every_item(workers):
    with make_pool("local", workers) as pool:
        got = dict(pool.imap_unordered(square, range(7)))
    assert got == {i: i * i for i in range(7)}


def test_local_pool_survives_a_killed_worker(tmp_path):
    table = fake_table(tmp_path, victim=2)
    pool = LocalPool(2)
    result = run_table(table, 6, 0, pool, tmp_path / "out", progress=False)
    assert pool.restarts == 1 and (tmp_path / "marker").exists()
    assert [r["seed"] for r in result["records"]] == list(range(6))
    data = json.loads((tmp_path / "out" / "fake.json").read_text())
    assert len(data["records"]) == 6
    assert "# fake: 6 records" in (tmp_path / "out" / "fake.md").read_text()
    assert not (tmp_path / "out" / "fake.json.partial").exists()


def test_a_unit_that_always_kills_its_worker_gives_up(tmp_path):
    def always(unit):
        os.kill(os.getpid(), signal.SIGKILL)

    with pytest.raises(RuntimeError, match="died"):
        list(LocalPool(2, retries=1).imap_unordered(always, range(2)))


def test_interrupted_run_resumes_from_its_records(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="stop here"):
        run_table(fake_table(tmp_path, fail_at=4), 8, 0, LocalPool(1), out, progress=False)
    store = RecordStore(out / "fake.json", "fake", {"table": "fake"})
    assert sorted(int(k.split("|")[1]) for k in store.records) == [0, 1, 2, 3]
    with open(out / "fake.json.partial", "a") as fh:  # a line cut short by a kill is ignored
        fh.write('{"key": "r|5", "conf')
    result = run_table(fake_table(tmp_path), 8, 0, LocalPool(2), out, progress=False)
    assert result["ran"] == 4 and [r["seed"] for r in result["records"]] == list(range(8))
    again = run_table(fake_table(tmp_path), 8, 0, LocalPool(2), out, progress=False)
    assert again["ran"] == 0 and "4 of 8 scenes resumed" not in again["markdown"].read_text()
    assert "8 of 8 scenes resumed" in again["markdown"].read_text()
    fresh = run_table(fake_table(tmp_path), 8, 0, LocalPool(2), out, progress=False, fresh=True)
    assert fresh["ran"] == 8  # --fresh ignores every record written before


def test_ray_matches_local_and_retries_a_killed_worker(tmp_path):
    pytest.importorskip("ray")
    _ray_can_pickle_this_module()
    local = run_table(fake_table(tmp_path / "a"), 6, 10, LocalPool(2), tmp_path / "a",
                      progress=False)
    (tmp_path / "b").mkdir()
    with make_pool("ray", workers=2) as pool:
        assert list(pool.imap_unordered(square, [3])) == [(0, 9)]
        remote = run_table(fake_table(tmp_path / "b", victim=12), 6, 10, pool, tmp_path / "b",
                           progress=False)
        assert "Ray" in pool.describe() and pool.workers == 2
    assert (tmp_path / "b" / "marker").exists()  # the worker died, Ray re-ran its unit
    assert [without_timing(r) for r in local["records"]] == \
        [without_timing(r) for r in remote["records"]]


def test_encoder_data_gets_the_application_pools():
    from tactofind.cli import build_parser

    args = build_parser().parse_args(["encoder", "data", "--out", "x", "--backend", "ray",
                                      "--address", "auto", "--workers", "4"])
    assert args.make_pool is make_pool and (args.backend, args.address, args.workers) == \
        ("ray", "auto", 4)


def test_render_only_merges_the_records_of_split_runs(tmp_path):
    from tactofind.bench.runner import render_table

    table = fake_table(tmp_path)
    with make_pool("local", workers=1) as pool:
        run_table(table, 3, 0, pool, tmp_path / "a", progress=False)
        run_table(table, 2, 10, pool, tmp_path / "b", progress=False)
    md = render_table(table, tmp_path / "a", (tmp_path / "b",), measured_at="abc1234").read_text()
    assert md.startswith("# fake: 5 records")
    assert "r: 5 scenes, seeds 0..11" in md and "measured at abc1234" in md


def test_render_only_refuses_records_of_another_configuration(tmp_path):
    """Records run with other options (other encoder weights, say) would be dropped from the
    rendered table without a word: rendering stops, names the file, and writes nothing."""
    from tactofind.bench.runner import render_table

    table = fake_table(tmp_path)
    with make_pool("local", workers=1) as pool:
        run_table(table, 3, 0, pool, tmp_path / "a", progress=False)
        run_table(table, 2, 10, pool, tmp_path / "b", progress=False)
    other = json.loads((tmp_path / "b" / "fake.json").read_text())
    other["config"]["weights"] = {"old": "old.pt"}
    (tmp_path / "b" / "fake.json").write_text(json.dumps(other))
    (tmp_path / "b" / "fake.json.partial").unlink(missing_ok=True)
    before = (tmp_path / "a" / "fake.md").read_text()
    with pytest.raises(ValueError, match=r"b/fake\.json holds records run with another "
                                         r"configuration.*'weights'"):
        render_table(table, tmp_path / "a", (tmp_path / "b",))
    assert (tmp_path / "a" / "fake.md").read_text() == before
    assert "# fake: 3 records" in before


def test_a_run_on_other_units_keeps_the_records_already_there(tmp_path):
    """Two runs into one folder (other seeds here; other --rows in practice): the second's
    report shows its own units, and the JSON still holds the first run's records."""
    out = tmp_path / "out"
    run_table(fake_table(tmp_path), 3, 0, LocalPool(1), out, progress=False)
    second = run_table(fake_table(tmp_path), 2, 10, LocalPool(1), out, progress=False)
    assert [r["seed"] for r in second["records"]] == [10, 11]
    assert "# fake: 2 records" in second["markdown"].read_text()
    kept = json.loads((out / "fake.json").read_text())["records"]
    assert sorted(r["seed"] for r in kept.values()) == [0, 1, 2, 10, 11]


def test_a_scene_whose_simulation_diverges_is_kept_named_and_counted_as_failed(tmp_path):
    """A PhysicsError ends that scene only: the run finishes, the JSON keeps the scene with
    its error (a resumed run does not retry it), and the report counts it as a failure and
    names it. Any other exception still stops the run
    (test_interrupted_run_resumes_from_its_records)."""
    out = tmp_path / "out"
    result = run_table(fake_table(tmp_path, diverge_at=2), 4, 0, LocalPool(1), out,
                       progress=False)
    assert [r["seed"] for r in result["records"]] == [0, 1, 2, 3]
    assert "BADQACC" in result["records"][2]["physics_error"]
    text = (out / "fake.md").read_text()
    assert "# fake: 4 records" in text and "| 2 | False |" in text  # seed 2 even: a failure now
    assert "counted as failures, the simulation diverged (PhysicsError): 1 scene(s): r seed 2" in text
    again = run_table(fake_table(tmp_path, diverge_at=2), 4, 0, LocalPool(1), out,
                      progress=False)
    assert again["ran"] == 0


def test_records_carry_the_commit_they_were_measured_at(tmp_path):
    """Every new record is stamped with the commit it ran at, so a report resumed across
    commits, or rendered from several runs, says which records came from where."""
    from tactofind.bench.provenance import commit, measured_at_summary

    out = tmp_path / "out"
    first = run_table(fake_table(tmp_path), 2, 0, LocalPool(1), out, progress=False)
    assert [r["commit"] for r in first["records"]] == [commit()] * 2
    data = json.loads((out / "fake.json").read_text())
    data["records"]["r|0"]["commit"] = "abc1234"  # as if measured at an earlier commit
    (out / "fake.json").write_text(json.dumps(data))
    resumed = run_table(fake_table(tmp_path), 3, 0, LocalPool(1), out, progress=False)
    assert resumed["ran"] == 1
    both = ", ".join(sorted(["abc1234", commit()]))
    assert f"the records were measured at {both}" in resumed["markdown"].read_text()
    assert measured_at_summary([{"row": "a", "commit": "x"}, {"row": "b", "commit": "y"},
                                {"row": "c"}]) == "x (rows: a); y (rows: b); unrecorded (rows: c)"
    assert measured_at_summary([{"row": "a"}]) == ""


def test_records_carry_their_world_and_a_record_of_another_world_runs_again(tmp_path):
    """Every new record carries the world fingerprint it was measured in; a resumed run keeps
    the records of the checked-out world and re-runs those of another (its code changed)."""
    from tactofind.bench.world_fingerprint import world_fingerprint

    out = tmp_path / "out"
    first = run_table(fake_table(tmp_path), 3, 0, LocalPool(1), out, progress=False)
    assert [r["world"] for r in first["records"]] == [world_fingerprint()] * 3
    data = json.loads((out / "fake.json").read_text())
    data["records"]["r|1"]["world"] = "0123456789ab"  # as if measured in an earlier world
    del data["records"]["r|2"]["world"]  # as if measured before fingerprints
    (out / "fake.json").write_text(json.dumps(data))
    again = run_table(fake_table(tmp_path), 3, 0, LocalPool(1), out, progress=False)
    assert again["ran"] == 2
    assert {r["world"] for r in again["records"]} == {world_fingerprint()}
    assert f"- world: {world_fingerprint()}" in again["markdown"].read_text()
