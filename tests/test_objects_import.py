"""Importing user meshes never ends the caller's process: adversarial meshes, crashing and
hanging decomposers, concurrent imports of one folder, a build killed with SIGKILL, the CLI.

Every mesh is made here (fixtures/adversarial.py and the generated families). The
fake decomposers below are found by the workers as ``f"{__name__}:<function>"``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fixtures.adversarial import EXPECTED, write_adversarial

from tactofind_envs.objects.builder.generators import generate
from tactofind_envs.objects.builder.importer import import_folder
from tactofind_envs.objects.builder.process import MASS_RANGE, manifold_to_trimesh
from tactofind_envs.objects.builder.settle import settle
from tactofind_envs.objects.builder.stages import coacd_decomposer
from tactofind_envs.objects.cache import Cache, cache_root

ROOT = Path(__file__).resolve().parents[1]


def segfault_decomposer(vertices, faces, seed, preprocess):
    os.kill(os.getpid(), signal.SIGSEGV)


def sleeping_decomposer(vertices, faces, seed, preprocess):
    time.sleep(600)


def marking_sleeper(vertices, faces, seed, preprocess):
    """Writes its pid where the killed-build test looks, then hangs."""
    Path(os.environ["TACTOFIND_TEST_MARKER"]).write_text(str(os.getpid()))
    time.sleep(600)


def gated_coacd(vertices, faces, seed, preprocess):
    """coacd once the concurrency test opens the gate: the first importer's build stays under
    way until the second importer has found its lock held."""
    gate = Path(os.environ["TACTOFIND_TEST_GATE"])
    deadline = time.monotonic() + 120
    while not (gate / "open").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    return coacd_decomposer(vertices, faces, seed, preprocess)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setenv("TACTOFIND_CACHE", str(root))
    return root


def _bracket_folder(folder: Path, names=("bracket",)) -> Path:
    """Non-convex generated composites (coacd runs on them), one file per name."""
    folder.mkdir(parents=True, exist_ok=True)
    for i, name in enumerate(names):
        manifold_to_trimesh(generate("composite", 2 + i, "train")[0]).export(folder / f"{name}.stl")
    return folder


def _check_physics(asset):
    """The checks the generated set passes: volume, mass, resting poses."""
    (vv, vf), parts = asset.load_meshes()
    import trimesh

    visual = trimesh.Trimesh(vv, vf, process=False)
    assert visual.is_watertight and asset.volume > 0
    assert abs(visual.volume - asset.volume) < 0.02 * asset.volume
    assert MASS_RANGE[0] * 0.999 <= asset.mass <= MASS_RANGE[1] * 1.001
    assert asset.stable_poses and len(parts) >= 1
    asset.build_spec().compile()
    for pose in asset.stable_poses:
        assert settle(asset.build_spec(), pose.quat, pose.z).rests(), (asset.name, pose)


def test_cache_location_follows_the_environment(cache):
    assert cache_root() == cache / "objects"


def test_adversarial_meshes_import_or_are_refused(tmp_path, cache):
    names = [n for n in EXPECTED if n != "dense_200k"]
    folder = tmp_path / "adversarial"
    write_adversarial(folder, names)
    result = import_folder(folder, jobs=2, timeout=60, progress=False)
    status = {r.name.removeprefix("user_"): r.status for r in result.reports}
    assert status == {n: EXPECTED[n] for n in names}
    by_name = {r.name: r for r in result.reports}
    sheet = by_name["user_flat_sheet"]
    assert "flat_sheet.ply" in sheet.reason and "no volume" in sheet.reason
    assert any("united" in w for w in by_name["user_overlapping_primitives"].warnings)
    assert any("closed" in w for w in by_name["user_open_cylinder"].warnings)
    assert any("millimetres" in w for w in by_name["user_in_millimetres"].warnings)
    assert any("kilometres" in w for w in by_name["user_in_kilometres"].warnings)
    for asset in result.assets:
        assert 0.02 <= max(asset.extents) <= 0.3
        _check_physics(asset)


@pytest.mark.slow
def test_a_200k_face_mesh_imports_within_the_limit(tmp_path, cache):
    folder = tmp_path / "dense"
    write_adversarial(folder, ["dense_200k"])
    result = import_folder(folder, jobs=1, timeout=120, progress=False)
    (report,) = result.reports
    assert report.status == "imported" and report.faces >= 190_000 and report.seconds <= 120
    (asset,) = result.assets
    _check_physics(asset)
    assert len(asset.load_meshes()[0][1]) <= 20_000


def test_a_segfaulting_decomposer_falls_back_to_the_hull(tmp_path, cache):
    folder = _bracket_folder(tmp_path / "crash")
    result = import_folder(folder, jobs=1, timeout=60, progress=False,
                           decomposer=f"{__name__}:segfault_decomposer")
    (report,) = result.reports
    assert report.status == "imported" and report.method == "hull"
    outcomes = {a["method"]: a for a in report.attempts}
    for method in ("coacd", "coacd-preprocess", "voxel-coacd"):
        assert outcomes[method]["outcome"] == "crashed"
        assert "SIGSEGV" in outcomes[method]["detail"]
    _check_physics(result.assets[0])
    entry = json.loads((cache / "objects" / report.key / "entry.json").read_text())
    assert entry["import"]["method"] == "hull"
    assert [a["outcome"] for a in entry["import"]["attempts"]][:2] == ["ok", "crashed"]


def test_a_hanging_decomposer_is_killed_within_the_time_limit(tmp_path, cache):
    folder = _bracket_folder(tmp_path / "hang")
    limit = 8.0
    result = import_folder(folder, jobs=1, timeout=limit, progress=False,
                           decomposer=f"{__name__}:sleeping_decomposer")
    (report,) = result.reports
    assert report.status == "imported" and report.method == "hull"
    assert report.seconds <= limit + 1.0
    assert "timeout" in [a["outcome"] for a in report.attempts]
    # a later import allowed more time rebuilds the entry that lost a step to the limit
    again = import_folder(folder, jobs=1, timeout=60, progress=False)
    assert again.reports[0].status == "imported" and again.reports[0].method == "coacd"
    assert import_folder(folder, jobs=1, timeout=60, progress=False).reports[0].status == "cached"


_IMPORT_SCRIPT = """
import json, os, sys
from pathlib import Path
from tactofind_envs.objects.builder.importer import import_folder
from tactofind_envs.objects.cache import Cache
sys.path.insert(0, {tests!r})
if "TACTOFIND_TEST_GATE" in os.environ:  # say when a lock was found held by another process
    take = Cache.lock
    def watched(self, key):
        lock = take(self, key)
        if lock is None:
            (Path(os.environ["TACTOFIND_TEST_GATE"]) / f"held-{{os.getpid()}}").touch()
        return lock
    Cache.lock = watched
result = import_folder({folder!r}, jobs=1, timeout=60, progress=False, decomposer={dec!r})
print(json.dumps({{r.name: [r.status, r.key] for r in result.reports}}))
"""


def _importer(folder, dec, env):
    code = _IMPORT_SCRIPT.format(tests=str(ROOT / "tests"), folder=str(folder), dec=dec)
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)


def test_two_processes_importing_one_folder_agree(tmp_path, cache):
    folder = _bracket_folder(tmp_path / "shared", names=("a", "b", "c"))
    gate = tmp_path / "gate"
    gate.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tests"), TACTOFIND_TEST_GATE=str(gate))
    procs = [_importer(folder, "test_objects_import:gated_coacd", env) for _ in range(2)]
    # The builds wait at the gate until one importer has met the other's lock: then both were
    # inside one build at once, whatever the machine's speed.
    deadline = time.monotonic() + 120
    while not list(gate.glob("held-*")) and time.monotonic() < deadline:
        assert all(p.poll() is None for p in procs), "an importer exited before they met"
        time.sleep(0.05)
    assert list(gate.glob("held-*")), "neither importer found the other's lock held"
    (gate / "open").touch()
    outs = []
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-2000:]
        outs.append(json.loads(out.strip().splitlines()[-1]))
    assert outs[0].keys() == outs[1].keys() == {"user_a", "user_b", "user_c"}
    for name in outs[0]:
        statuses = sorted([outs[0][name][0], outs[1][name][0]])
        assert statuses == ["cached", "imported"], (name, statuses)  # built exactly once
        assert outs[0][name][1] == outs[1][name][1]
    root = cache / "objects"
    assert not list(root.glob(".build-*")) and not list(root.glob(".old-*"))
    for _, key in outs[0].values():
        entry = Cache(root).entry(key)
        assert entry["import"]["method"] == "coacd"
        for kind in ("visual", "collision"):
            assert (root / key / entry["files"][kind]["path"]).exists()


def test_a_build_killed_with_sigkill_leaves_a_consistent_cache(tmp_path, cache):
    folder = _bracket_folder(tmp_path / "killed")
    marker = tmp_path / "worker.pid"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tests"), TACTOFIND_TEST_MARKER=str(marker))
    proc = _importer(folder, "test_objects_import:marking_sleeper", env)
    deadline = time.monotonic() + 60
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert marker.exists(), proc.stderr.read() if proc.poll() is not None else "no marker"
    root = cache / "objects"
    assert list(root.glob(".build-*"))  # the build is under way
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    worker = int(marker.read_text())
    gone = time.monotonic() + 10
    while time.monotonic() < gone:  # the orphaned worker notices and exits
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.2)
    else:
        pytest.fail(f"worker {worker} outlived its killed caller")
    assert not [p for p in root.iterdir() if not p.name.startswith(".")]  # no entry published
    result = import_folder(folder, jobs=1, timeout=60, progress=False)  # lock was released
    assert [r.status for r in result.reports] == ["imported"]
    assert not list(root.glob(".build-*"))  # the stale build folder was cleared
    _check_physics(result.assets[0])


def test_cli_import_writes_the_report_and_sets_the_exit_code(tmp_path, cache, capsys):
    from tactofind.cli import main

    folder = _bracket_folder(tmp_path / "cli")
    write_adversarial(folder, ["flat_sheet", "open_cylinder"])
    out = tmp_path / "report"
    assert main(["objects", "import", str(folder), "--out", str(out), "--jobs", "2",
                 "--timeout", "60"]) == 0
    printed = capsys.readouterr().out
    assert "| object | faces | parts | method | seconds | warnings |" in printed
    assert "REFUSED" in printed
    for name in ("import_report.md", "import_report.json", "sheet.png"):
        assert (out / name).stat().st_size > 0
    report = json.loads((out / "import_report.json").read_text())
    assert {o["name"]: o["status"] for o in report["objects"]} == {
        "user_bracket": "imported", "user_flat_sheet": "refused", "user_open_cylinder": "imported"}
    # --strict: a refusal is an error; a second run reads the cache
    assert main(["objects", "import", str(folder), "--out", str(out), "--strict",
                 "--no-sheet"]) == 1
    assert "cached" in (out / "import_report.md").read_text()
    assert main(["objects", "import", str(tmp_path / "missing"), "--out", str(out)]) == 2
    with pytest.raises(SystemExit) as info:
        main(["objects", "import", str(folder), "--jobs", "0"])
    assert info.value.code == 2


@pytest.mark.parametrize("kwargs, message", [
    ({"timeout": 0}, "timeout=0"), ({"jobs": 0}, "jobs=0"), ({"rescale": 5.0}, "rescale=5.0"),
    ({"decomposer": "no_such_module:fn"}, "decomposer='no_such_module:fn'"),
    ({"decomposer": "coacd"}, "module:function"),
])
def test_bad_parameters_are_named(tmp_path, cache, kwargs, message):
    folder = _bracket_folder(tmp_path / "params")
    with pytest.raises(ValueError, match=message):
        import_folder(folder, progress=False, **kwargs)


def test_unit_guess_and_rescale():
    from tactofind_envs.objects.builder.stages import unit_scale

    assert unit_scale(0.12, None) == (1.0, None)
    factor, note = unit_scale(120.0, None)
    assert factor == 1e-3 and "millimetres" in note
    factor, note = unit_scale(1.2e-4, None)
    assert factor == 1e3 and "kilometres" in note
    factor, note = unit_scale(12.0, None)
    assert factor == 1e-2 and "centimetres" in note
    factor, note = unit_scale(1e7, None)
    assert np.isclose(factor * 1e7, 0.12) and "no unit" in note
    assert unit_scale(120.0, 0.1) == (0.1 / 120.0, None)


def test_punched_holes_are_filled_and_reported():
    from tactofind_envs.objects.builder.repair import repair

    mesh = manifold_to_trimesh(generate("bottle", 5, "train")[0])
    volume = mesh.volume
    mesh.update_faces(np.random.default_rng(0).uniform(size=len(mesh.faces)) > 0.02)
    assert not mesh.is_watertight
    solid, notes = repair(mesh, "holes.ply")
    assert any("filled small holes" in n for n in notes)
    assert abs(solid.volume() - volume) < 0.01 * volume
