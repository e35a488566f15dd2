"""Every `tactofind` subcommand runs as shipped: its default flags, only the budget made tiny
(the smallest scene, episode, step and trial counts, one worker) and the outputs in a
temporary `--out`, in this process through `tactofind.cli.main`. A command whose extra is not
installed is skipped with the reason. The two that take about 10 s each on one core
(`retrieve`'s whole episode, `objects show`'s 32 renders) are `slow`; the others take about
17 s together."""

from __future__ import annotations

import importlib.util
import json
import shutil

import pytest

from tactofind.cli import main

RL = ["--task", "Localize-v1", "--algo", "maskable_ppo", "--steps", "16", "--seeds", "1",
      "--eval-episodes", "1", "--n-envs", "1", "--curve-points", "0", "--object-set",
      "primitives", "--max-episode-steps", "3", "--num-objects", "1", "--log-dir", ""]
TABLE_ROW = "ours, 1 object"  # localization's cheapest row


def _needs(extra: str, *modules: str) -> None:
    """Skip, naming the extra, when one of its packages is not installed."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"needs the [{extra}] extra ({', '.join(missing)} not installed)")


@pytest.fixture(autouse=True)
def _the_command_line_needs_the_policies_extra():
    """Every subcommand runs through the [policies] extra (torch, SB3): without it, each test
    skips naming it (.ci/run also runs this file in a fresh install of that extra alone)."""
    _needs("policies", "torch", "stable_baselines3", "sb3_contrib", "matplotlib", "tqdm")


@pytest.fixture()
def synthetic_data(tmp_path):
    """A tapping dataset of synthetic shapes (train and val), made without the simulator."""
    from test_encoder_synth import fake_tap, make_assets

    from tactofind_policies.encoder.data import generate

    root = tmp_path / "synthetic"
    generate(root, poses=3, jobs=1, objects=make_assets(6), tap_fn=fake_tap, progress=False)
    generate(root, split="val", poses=3, jobs=1, objects=make_assets(4, seed=5),
             tap_fn=fake_tap, progress=False)
    return root


@pytest.mark.slow
def test_retrieve(tmp_path):
    out = tmp_path / "retrieve"
    assert main(["retrieve", "--num-objects", "1", "--out", str(out)]) == 0
    assert (out / "occupancy.png").is_file() and (out / "taps.png").is_file()


@pytest.mark.slow
def test_objects_show(tmp_path):
    sheet = tmp_path / "sheet.png"
    assert main(["objects", "show", "--object-split", "val", "--out", str(sheet),
                 "--size", "16"]) == 0
    assert sheet.stat().st_size > 0


def test_objects_build_one_object(tmp_path):
    _needs("objects", "trimesh", "coacd", "manifold3d")
    from tactofind_envs.objects.builder.cli import _SLOW_FIRST
    from tactofind_envs.objects.builder.plan import plan

    name = next(item.name for item in plan() if item.family not in _SLOW_FIRST)
    out = tmp_path / "meshes"
    assert main(["objects", "build", "--only", name, "--out", str(out), "--workers", "1"]) == 0
    assert name in {e["name"] for e in json.loads((out / "catalog.json").read_text())["objects"]}


def test_objects_import(tmp_path, monkeypatch):
    _needs("objects", "trimesh", "coacd", "manifold3d")
    from tactofind_envs.objects.catalog import default_root

    monkeypatch.setenv("TACTOFIND_CACHE", str(tmp_path / "cache"))
    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(default_root() / "bottle_test_00" / "visual.obj", folder / "bottle.obj")
    out = tmp_path / "report"
    assert main(["objects", "import", str(folder), "--out", str(out), "--workers", "1",
                 "--no-sheet"]) == 0
    assert (out / "import_report.md").is_file()


def test_encoder_data(tmp_path, monkeypatch):
    """Two objects of the val split (the command's object list cut short), one pose each."""
    from tactofind_policies.encoder import data

    everything = data._default_objects
    monkeypatch.setattr(data, "_default_objects",
                        lambda split, object_set=None: everything(split, object_set)[:2])
    out = tmp_path / "data"
    assert main(["encoder", "data", "--out", str(out), "--object-split", "val", "--poses", "1",
                 "--workers", "1"]) == 0
    assert list((out / "val").iterdir())


def test_encoder_train_and_eval(tmp_path, synthetic_data, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default --log-dir is runs/... in the current directory
    assert main(["encoder", "train", "--data", str(synthetic_data), "--steps", "2",
                 "--threads", "1"]) == 0
    (weights,) = tmp_path.glob("runs/encoder-transformer-infonce/encoder.pt")
    assert main(["encoder", "eval", "--data", str(synthetic_data), "--weights", str(weights),
                 "--trials", "5", "--candidates", "2"]) == 0
    assert main(["encoder", "eval", "--data", str(synthetic_data), "--trials", "5",
                 "--candidates", "2"]) == 0  # the shipped weights


def test_bench_tables_and_replay(tmp_path):
    out = tmp_path / "tables"
    assert main(["bench", "tables", "--only", "localization", "--rows", TABLE_ROW, "--scenes",
                 "1", "--out", str(out), "--workers", "1"]) == 0
    assert (out / "localization.md").is_file() and (out / "localization.json").is_file()
    report = tmp_path / "replay.md"
    assert main(["bench", "replay", "--only", "localization", "--records", str(out),
                 "--per-row", "1", "--report", str(report), "--workers", "1"]) == 0
    assert report.is_file()


def test_bench_rl(tmp_path):
    assert main(["bench", "rl", *RL, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "rl_localize_primitive_maskable_ppo.md").is_file()


def test_record(tmp_path):
    _needs("data", "minari")
    out = tmp_path / "dataset"
    assert main(["record", "--policy", "random", "--episodes", "1", "--reference-episodes", "1",
                 "--env-kwarg", "num_objects=1", "--env-kwarg", "fidelity=kinematic",
                 "--out", str(out)]) == 0
    assert out.exists()
