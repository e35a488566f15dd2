"""Reproducible builds and the command line of the object set."""

from __future__ import annotations

import json

import pytest

from tactofind.cli import main
from tactofind_envs.objects.builder.cli import build
from tactofind_envs.objects.builder.generators import FAMILIES, generate
from tactofind_envs.objects.builder.plan import build_entry, plan
from tactofind_envs.objects.catalog import default_root, read_catalog


def _committed(name):
    return next(e for e in read_catalog()["objects"] if e["name"] == name)


@pytest.mark.parametrize("name", ["mug_train_00", "prism_val_01"])
def test_rebuilding_an_object_gives_identical_bytes(tmp_path, name):
    item = next(p for p in plan() if p.name == name)
    entry = build_entry(item, tmp_path)
    committed = _committed(name)
    assert json.dumps(entry, sort_keys=True) == json.dumps(committed, sort_keys=True)
    for kind in ("visual", "collision"):
        rel = committed["files"][kind]["path"]
        assert (tmp_path / rel).read_bytes() == (default_root() / rel).read_bytes()


def test_full_build_removes_only_stale_object_folders(tmp_path, monkeypatch):
    import tactofind_envs.objects.builder.cli as cli

    (tmp_path / "old_object").mkdir()
    (tmp_path / "old_object" / "visual.obj").write_text("o visual\n")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "keep.txt").write_text("mine\n")
    one = [p for p in plan() if p.name == "box_val_00"]
    monkeypatch.setattr(cli, "plan", lambda: one)
    build(jobs=1, out=tmp_path, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box_val_00", "catalog.json", "notes"]


def test_build_only_writes_a_catalog_and_no_temp_files(tmp_path):
    entries, seconds = build(jobs=1, out=tmp_path, only="cone_test_00", progress=False)
    assert [e["name"] for e in entries] == ["cone_test_00"] and seconds > 0
    assert [e["name"] for e in read_catalog(tmp_path)["objects"]] == ["cone_test_00"]
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]


def test_generators_are_deterministic_and_watertight():
    for family in FAMILIES:
        a, _ = generate(family, 123, "val")
        b, _ = generate(family, 123, "val")
        assert a.volume() == b.volume() > 0 and a.genus() == b.genus()
        mesh = a.to_mesh()
        assert len(mesh.tri_verts) > 0
    with pytest.raises(ValueError, match="unknown family"):
        generate("teapot", 0, "train")


def test_objects_build_command_rebuilds_the_named_object(tmp_path):
    """`tactofind objects build --only NAME --out DIR` writes that object, as committed."""
    assert main(["objects", "build", "--jobs", "1", "--only", "cone_test_00",
                 "--out", str(tmp_path)]) == 0
    (entry,) = read_catalog(tmp_path)["objects"]
    committed = _committed("cone_test_00")
    poses, committed_poses = entry.pop("stable_poses"), committed.pop("stable_poses")
    assert json.dumps(entry, sort_keys=True) == json.dumps(committed, sort_keys=True)
    # Stable poses are a Monte Carlo estimate over a convex hull (trimesh), whose last bits
    # differ between CPUs: the same resting heights, the same probability per height within
    # 0.03, and the order among a symmetric object's equal poses may differ.
    assert by_height(poses).keys() == by_height(committed_poses).keys()
    for height, probability in by_height(poses).items():
        assert probability == pytest.approx(by_height(committed_poses)[height], abs=0.03)
    for kind in ("visual", "collision"):
        assert (tmp_path / entry["files"][kind]["path"]).is_file()


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: tactofind")
    for command in ("retrieve", "objects", "encoder", "bench"):
        assert command in out, out
    with pytest.raises(SystemExit) as exit_info:
        main(["objects", "--help"])
    out = capsys.readouterr().out
    assert exit_info.value.code == 0 and "build" in out and "show" in out


def by_height(poses: list[dict]) -> dict:
    """Total probability of the stable poses at each (height, z, radius), rounded to 0.1 mm."""
    total: dict = {}
    for pose in poses:
        key = (round(pose["height"], 4), round(pose["z"], 4), round(pose["radius_xy"], 4))
        total[key] = total.get(key, 0.0) + pose["probability"]
    return total
