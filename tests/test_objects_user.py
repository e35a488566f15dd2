"""The user's own meshes: folders of files or of sub-folders, rescale, cache, clear errors.

The fixture folder mixes STL, OBJ (in a sub-folder), GLB and PLY files and a README. Crashes,
hangs, concurrency and killed builds are in test_objects_import.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tactofind_envs.objects import load_object_set
from tactofind_envs.objects.builder import importer as importer_mod
from tactofind_envs.objects.builder.generators import generate
from tactofind_envs.objects.builder.process import manifold_to_trimesh
from tactofind_envs.objects.builder.settle import settle
from tactofind_envs.objects.errors import MeshError


@pytest.fixture
def cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setenv("TACTOFIND_CACHE", str(root))
    return root


def _snapshot(root):
    """Every cache file but the (empty, persistent) lock files."""
    if not root.exists():
        return {}
    return {p.relative_to(root): p.read_bytes() for p in root.rglob("*")
            if p.is_file() and ".locks" not in p.parts}


def _generated(family, seed):
    return manifold_to_trimesh(generate(family, seed, "train")[0])


@pytest.fixture
def user_folder(tmp_path):
    folder = tmp_path / "my_objects"
    folder.mkdir()
    _generated("box", 1).export(folder / "Soap Bar.stl")
    (folder / "bracket").mkdir()  # one folder per object; non-convex, so coacd runs
    _generated("composite", 2).export(folder / "bracket" / "model.obj")
    _generated("cone", 6).export(folder / "lamp.glb")
    _generated("superquadric", 7).export(folder / "pebble.ply")
    (folder / "README.md").write_text("my objects\n")
    return folder


def test_user_folder_end_to_end(user_folder, cache):
    assets = load_object_set(object_set=str(user_folder))
    assert sorted(a.name for a in assets) == ["user_bracket", "user_lamp", "user_pebble",
                                             "user_soap_bar"]
    assert next(a for a in assets if a.name == "user_bracket").num_parts >= 2  # decomposed
    for asset in assets:
        assert asset.split == "user" and asset.family == "user"
        assert 0.05 <= asset.mass <= 0.6 and asset.stable_poses
        spec = asset.build_spec()
        spec.compile()
        pose = asset.stable_poses[0]
        assert settle(asset.build_spec(), pose.quat, pose.z).rests()
    import gymnasium as gym

    import tactofind_envs  # noqa: F401

    env = gym.make("TactoFind/Localize-v1", object_set=str(user_folder), num_objects=2)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_second_load_uses_the_cache(user_folder, cache, monkeypatch):
    first = load_object_set(object_set=user_folder)
    before = _snapshot(cache)

    def boom(*args, **kwargs):
        raise AssertionError("rebuilt although cached")

    monkeypatch.setattr(importer_mod, "Call", boom)
    second = load_object_set(object_set=user_folder)
    assert first == second and _snapshot(cache) == before


def test_rescale_sets_the_largest_dimension(user_folder, cache):
    (asset,) = [a for a in load_object_set(object_set=user_folder, rescale=0.1)
                if a.name == "user_soap_bar"]
    assert abs(max(asset.extents) - 0.1) < 1e-3


@pytest.mark.parametrize("content, message", [
    (b"", "empty"),
    (b"solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex garbage", "mesh"),
    (bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8)), "mesh"),
])
def test_bad_files_name_the_file(tmp_path, cache, content, message):
    folder = tmp_path / "bad"
    folder.mkdir()
    _generated("cone", 3).export(folder / "good.stl")
    bad = folder / "broken.stl"
    bad.write_bytes(content)
    with pytest.raises(MeshError, match=message) as info:
        load_object_set(object_set=folder)
    assert str(bad) in str(info.value)


def test_non_mesh_file_names_the_file(tmp_path, cache):
    folder = tmp_path / "bad"
    folder.mkdir()
    (folder / "table.csv").write_text("a,b\n1,2\n")
    with pytest.raises(MeshError, match="not a mesh file") as info:
        load_object_set(object_set=folder)
    assert "table.csv" in str(info.value)
    (folder / "table.csv").unlink()
    (folder / "notes.obj").write_text("this is not geometry\n")
    with pytest.raises(MeshError, match="notes.obj"):
        load_object_set(object_set=folder)


def test_open_mesh_is_repaired_not_refused(tmp_path, cache):
    folder = tmp_path / "open"
    folder.mkdir()
    sheet = trimesh.creation.box((0.1, 0.1, 0.1))
    sheet.update_faces(np.arange(len(sheet.faces)) >= 2)  # drop one side: an open box
    sheet.export(folder / "open_box.obj")
    (asset,) = load_object_set(object_set=folder)
    assert abs(asset.volume - 1e-3) < 5e-5  # closed again: the full cube
    pose = asset.stable_poses[0]
    assert settle(asset.build_spec(), pose.quat, pose.z).rests()


def test_interrupted_import_leaves_the_cache_unchanged(user_folder, cache, monkeypatch):
    load_object_set(object_set=user_folder)  # fill the cache with the good objects
    before = _snapshot(cache)
    _generated("cup", 4).export(user_folder / "late.ply")
    real_wait = importer_mod.wait_any

    def interrupt(calls, timeout):
        real_wait(calls, timeout)
        raise KeyboardInterrupt  # Ctrl-C while a worker builds the new object

    monkeypatch.setattr(importer_mod, "wait_any", interrupt)
    with pytest.raises(KeyboardInterrupt):
        load_object_set(object_set=user_folder)
    assert _snapshot(cache) == before
    assert not list((cache / "objects").glob(".build-*"))
    monkeypatch.setattr(importer_mod, "wait_any", real_wait)  # and the lock was released:
    assert len(load_object_set(object_set=user_folder)) == 5


def test_implausible_size_is_read_in_a_guessed_unit(tmp_path, cache):
    folder = tmp_path / "mm"
    folder.mkdir()
    mesh = _generated("box", 5)
    mesh.apply_scale(1000.0)  # millimetres
    mesh.export(folder / "in_mm.stl")
    (asset,) = load_object_set(object_set=folder)
    assert np.allclose(sorted(asset.extents), sorted(mesh.extents / 1000.0), atol=1e-3)
    (asset,) = load_object_set(object_set=folder, rescale=0.12)
    assert abs(max(asset.extents) - 0.12) < 1e-3
