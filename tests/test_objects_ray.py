"""`tactofind objects import|build --backend ray`: the same records and files as the local
workers, a crashing decomposer is still only a recorded attempt inside a Ray task, a killed Ray
worker loses only its mesh (Ray re-runs it), and a bad --backend is a clear error."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
from fixtures.adversarial import write_adversarial

from tactofind.cli import main
from tactofind_envs.objects.builder.generators import generate
from tactofind_envs.objects.builder.importer import import_folder
from tactofind_envs.objects.builder.process import manifold_to_trimesh
from tactofind_envs.objects.builder.stages import coacd_decomposer
from tactofind_envs.objects.cache import Cache

TESTS = str(Path(__file__).resolve().parent)


def segfault_decomposer(vertices, faces, seed, preprocess):
    os.kill(os.getpid(), signal.SIGSEGV)


# Per-mesh limit in these tests: far above any step, so a loaded machine (CI runs two test
# workers beside Ray) never turns a slow decomposition into a timeout fallback, which would make
# the two backends' records differ for a reason these tests are not about.
NO_TIMEOUT = 900


def kills_its_ray_worker_once(vertices, faces, seed, preprocess):
    """The first call kills the Ray worker running the unit (the parent of this isolated
    worker's forkserver); later calls decompose as usual. A forkserver started before the
    ray_session fixture set the marker variable (another test module, same pytest worker) runs
    the local comparison without it: there is nothing to kill there."""
    name = os.environ.get("TACTOFIND_TEST_MARKER")
    marker = Path(name) if name else None
    if marker is not None and not marker.exists():
        forkserver = os.getppid()
        ray_worker = int(Path(f"/proc/{forkserver}/stat").read_text().rsplit(")", 1)[1].split()[1])
        marker.write_bytes(Path(f"/proc/{ray_worker}/cmdline").read_bytes())
        os.kill(ray_worker, signal.SIGKILL)
    return coacd_decomposer(vertices, faces, seed, preprocess)


@pytest.fixture(scope="module")
def ray_session(tmp_path_factory):
    """One embedded Ray of 2 CPUs for the module; its workers find this module (PYTHONPATH)
    and the marker file of the killed-worker test."""
    ray = pytest.importorskip("ray")
    marker = tmp_path_factory.mktemp("marker") / "killed"
    saved = {k: os.environ.get(k) for k in ("PYTHONPATH", "TACTOFIND_TEST_MARKER")}
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (TESTS, saved["PYTHONPATH"]) if p)
    os.environ["TACTOFIND_TEST_MARKER"] = str(marker)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield marker
    ray.shutdown()
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    """Two meshes coacd decomposes and one the importer refuses."""
    folder = tmp_path_factory.mktemp("meshes")
    manifold_to_trimesh(generate("composite", 2, "train")[0]).export(folder / "bracket.stl")
    write_adversarial(folder, ["flat_sheet", "flipped_normals"])
    return folder


def _records(report_json: Path) -> list[dict]:
    """The report's records without their timing fields."""
    objects = json.loads(report_json.read_text())["objects"]
    for record in objects:
        record.pop("seconds")
        for attempt in record["attempts"]:
            attempt.pop("seconds")
    return objects


def _cache_files(root: Path) -> dict[str, bytes]:
    """Every published file of a cache, entry.json without its timing fields."""
    out = {}
    for path in sorted(root.glob("[!.]*/*")):  # not .locks/
        if path.name == "entry.json":
            entry = json.loads(path.read_text())
            entry["import"].pop("seconds")
            for attempt in entry["import"]["attempts"]:
                attempt.pop("seconds")
            out[str(path.relative_to(root))] = json.dumps(entry, sort_keys=True).encode()
        else:
            out[str(path.relative_to(root))] = path.read_bytes()
    return out


def _import(folder, tmp_path, monkeypatch, name, *flags) -> tuple[list[dict], dict]:
    monkeypatch.setenv("TACTOFIND_CACHE", str(tmp_path / name))
    code = main(["objects", "import", str(folder), "--out", str(tmp_path / f"{name}-report"),
                 "--timeout", str(NO_TIMEOUT), "--no-sheet", *flags])
    assert code == 0
    return _records(tmp_path / f"{name}-report" / "import_report.json"), \
        _cache_files(tmp_path / name / "objects")


def test_import_on_ray_gives_the_records_and_files_of_the_local_workers(
        ray_session, meshes, tmp_path, monkeypatch):
    local = _import(meshes, tmp_path, monkeypatch, "local", "--jobs", "2")
    remote = _import(meshes, tmp_path, monkeypatch, "ray", "--backend", "ray", "--workers", "2")
    assert [(r["name"], r["status"], r["method"]) for r in local[0]] == [
        ("user_bracket", "imported", "coacd"), ("user_flat_sheet", "refused", ""),
        ("user_flipped_normals", "imported", "coacd")]
    assert remote[0] == local[0]
    assert remote[1] == local[1] and len(local[1]) == 2 * 3 + 1  # 2 imported (3 files), 1 refused
    # a second run on Ray reads the cache this process wrote
    again = _import(meshes, tmp_path, monkeypatch, "ray", "--backend", "ray")
    assert [r["status"] for r in again[0]] == ["cached", "refused", "cached"]


def test_a_segfault_inside_a_ray_task_is_a_recorded_attempt(ray_session, tmp_path):
    from tactofind.jobs import make_pool

    folder = tmp_path / "crash"
    folder.mkdir()
    manifold_to_trimesh(generate("composite", 2, "train")[0]).export(folder / "bracket.stl")
    with make_pool("ray") as pool:
        result = import_folder(folder, timeout=NO_TIMEOUT, progress=False, cache=Cache(tmp_path / "c"),
                               decomposer="test_objects_ray:segfault_decomposer",
                               map_fn=pool.imap_unordered, jobs=pool.workers)
    (report,) = result.reports
    assert report.status == "imported" and report.method == "hull"
    crashed = [a for a in report.attempts if a["outcome"] == "crashed"]
    assert len(crashed) == 3 and all("SIGSEGV" in a["detail"] for a in crashed)
    assert result.assets and result.jobs == 2


def test_a_killed_ray_worker_loses_only_its_mesh(ray_session, meshes, tmp_path):
    from tactofind.jobs import make_pool

    kwargs = dict(timeout=NO_TIMEOUT, progress=False,
                  decomposer="test_objects_ray:kills_its_ray_worker_once")
    with make_pool("ray") as pool:
        remote = import_folder(meshes, cache=Cache(tmp_path / "ray"), map_fn=pool.imap_unordered,
                               **kwargs)
    assert "ray::" in ray_session.read_text()  # a Ray worker was killed; Ray re-ran its unit
    local = import_folder(meshes, cache=Cache(tmp_path / "local"), jobs=2, **kwargs)
    strip = [{**vars(r), "seconds": 0, "attempts": [{**a, "seconds": 0} for a in r.attempts]}
             for r in (*remote.reports, *local.reports)]
    differ = [(ray["name"], key, ray[key], here.get(key))
              for ray, here in zip(strip[:3], strip[3:], strict=True)
              for key in ray if ray[key] != here.get(key)]
    assert not differ, f"Ray vs local records differ (name, field, ray, local): {differ}"
    assert [r.status for r in remote.reports] == ["imported", "refused", "imported"]


def test_build_on_ray_writes_the_bytes_of_a_local_build(ray_session, tmp_path):
    for name, flags in (("local", ["--workers", "1"]), ("ray", ["--backend", "ray"])):
        assert main(["objects", "build", "--only", "cone_test_00", "--out", str(tmp_path / name),
                     *flags]) == 0
    files = {p.relative_to(tmp_path / "local") for p in (tmp_path / "local").rglob("*")}
    assert {Path("catalog.json"), Path("cone_test_00/collision.obj")} <= files
    for rel in files:
        if (tmp_path / "local" / rel).is_file():
            assert (tmp_path / "ray" / rel).read_bytes() == (tmp_path / "local" / rel).read_bytes()


@pytest.mark.parametrize("command", [["import", "FOLDER"], ["build", "--only", "cone_test_00"]])
def test_a_bad_backend_is_a_clear_error(command, meshes, tmp_path, capsys):
    argv = ["objects", *[str(meshes) if c == "FOLDER" else c for c in command],
            "--out", str(tmp_path / "out")]
    with pytest.raises(SystemExit) as info:
        main([*argv, "--backend", "dask"])
    assert info.value.code == 2
    assert "invalid choice: 'dask' (choose from 'local', 'ray')" in capsys.readouterr().err
    assert main([*argv, "--address", "auto"]) == 2  # a cluster address needs --backend ray
    assert "--address names a Ray cluster: use it with --backend ray" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_objects_commands_take_the_backend_flags():
    from tactofind.cli import build_parser
    from tactofind.jobs import make_pool

    for argv in (["objects", "import", "x"], ["objects", "build"]):
        args = build_parser().parse_args([*argv, "--backend", "ray", "--address", "auto",
                                          "--jobs", "3"])
        assert (args.backend, args.address, args.jobs, args.make_pool) == ("ray", "auto", 3,
                                                                           make_pool)
        assert build_parser().parse_args([*argv, "--workers", "4"]).jobs == 4
