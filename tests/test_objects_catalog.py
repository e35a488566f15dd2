"""The committed object set: catalog contents, splits, files, metadata and MuJoCo specs."""

from __future__ import annotations

import pickle
import re
from collections import Counter

import mujoco
import numpy as np
import pytest

from tactofind_envs.objects import SPLITS, ObjectAsset, load_object_set
from tactofind_envs.objects.builder.plan import HELD_OUT_FAMILY, plan
from tactofind_envs.objects.builder.process import MAX_PART_VERTS, MAX_PARTS
from tactofind_envs.objects.catalog import default_root, read_catalog
from tactofind_envs.objects.meshio import file_sha256, read_obj

ALL = {s: load_object_set(split=s) for s in SPLITS}
EVERY = [a for s in SPLITS for a in ALL[s]]


def sample(assets: list[ObjectAsset]) -> list[ObjectAsset]:
    """One object per (family, split): the fast default run covers every kind of object."""
    seen, out = set(), []
    for a in assets:
        if (a.family, a.split) not in seen:
            seen.add((a.family, a.split))
            out.append(a)
    return out


def test_catalog_matches_plan_and_split_sizes():
    names = [e["name"] for e in read_catalog()["objects"]]
    assert sorted(names) == sorted(p.name for p in plan())
    assert len(ALL["train"]) == 150
    assert len(ALL["val"]) >= 25 and len(ALL["test"]) >= 25
    assert len(EVERY) >= 200


def test_splits_are_disjoint_and_test_holds_out_a_family():
    names = {s: {a.name for a in ALL[s]} for s in SPLITS}
    assert not names["train"] & names["val"] and not names["train"] & names["test"]
    assert not names["val"] & names["test"]
    families = {s: {a.family for a in ALL[s]} for s in SPLITS}
    assert HELD_OUT_FAMILY in families["test"]
    assert HELD_OUT_FAMILY not in families["train"] | families["val"]
    assert len(families["train"]) >= 8
    assert all(a.split == s for s in SPLITS for a in ALL[s])


def test_invalid_split_is_a_clear_error():
    with pytest.raises(ValueError, match="object_split"):
        load_object_set(split="training")


@pytest.mark.parametrize("asset", EVERY, ids=lambda a: a.name)
def test_metadata_is_plausible(asset):
    assert re.fullmatch(r"[a-z0-9_]+", asset.name)
    assert 0.05 <= asset.mass <= 0.6
    assert 250 <= asset.density <= 900  # 400-600 unless the mass range needs more
    assert asset.volume > 0
    ext = np.asarray(asset.extents)
    assert 0.075 <= ext.max() <= 0.205 and max(ext[:2]) <= 0.165 and ext[2] <= 0.205
    assert np.linalg.norm(asset.com) < 2e-5  # origin at the centre of mass
    assert asset.stable_poses
    probs = [p.probability for p in asset.stable_poses]
    assert probs == sorted(probs, reverse=True) and abs(sum(probs) - 1) < 1e-4
    for pose in asset.stable_poses:
        assert abs(np.linalg.norm(pose.quat) - 1) < 1e-6
        assert 0 < pose.z < pose.height <= 0.21 and 0 < pose.radius_xy < 0.15


@pytest.mark.parametrize("asset", EVERY, ids=lambda a: a.name)
def test_files_match_catalog_and_caps(asset):
    assert file_sha256(asset.visual_path) == asset.visual_sha256
    assert file_sha256(asset.collision_path) == asset.collision_sha256
    parts = read_obj(asset.collision_path, asset.collision_sha256)
    assert 1 <= len(parts) == asset.num_parts <= MAX_PARTS
    assert all(4 <= len(v) <= MAX_PART_VERTS for _, v, _ in parts)


def test_counts_per_family():
    counts = Counter((a.family, a.split) for a in EVERY)
    assert all(counts[(f, "train")] >= 15 for f in {a.family for a in ALL["train"]})


def test_asset_is_cheap_to_pickle():
    asset = ALL["train"][0]
    blob = pickle.dumps(asset)
    assert len(blob) < 4000
    assert pickle.loads(blob) == asset


@pytest.mark.parametrize("asset", sample(EVERY), ids=lambda a: a.name)
def test_spec_compiles_alone_with_the_contract(asset):
    spec = asset.build_spec()
    bodies = [b for b in spec.worldbody.bodies]
    assert [b.name for b in bodies] == ["object"] and not bodies[0].joints
    model = spec.compile()
    body = model.body("object")
    assert model.njnt == 0
    assert abs(model.body_mass[body.id] - asset.mass) < 1e-9
    groups = Counter(int(g) for g in model.geom_group)
    assert groups[3] == asset.num_parts and groups[2] == 1
    for g in range(model.ngeom):
        if model.geom_group[g] == 3:
            assert (model.geom_contype[g], model.geom_conaffinity[g]) == (1, 3)
            assert np.allclose(model.geom_friction[g], [0.5, 0.005, 0.0001])
        else:
            assert (model.geom_contype[g], model.geom_conaffinity[g]) == (0, 0)


@pytest.mark.slow
@pytest.mark.parametrize("asset", EVERY, ids=lambda a: a.name)
def test_every_spec_compiles_alone(asset):
    model = asset.build_spec().compile()
    assert model.nbody == 2 and model.ngeom == asset.num_parts + 1


def test_specs_attach_twice_under_prefixes():
    parent = mujoco.MjSpec()
    for i, asset in enumerate(sample(ALL["train"])[:3] * 2):
        frame = parent.worldbody.add_frame(pos=[0.2 * i, 0, 0.1])
        frame.attach_body(asset.build_spec().body("object"), f"obj{i}_", "").add_freejoint()
    model = parent.compile()
    assert model.nbody == 7 and model.njnt == 6


def test_default_root_is_the_repo_meshes_folder():
    assert (default_root() / "catalog.json").exists()
