"""`--ship` writes into the source checkout's package folder and refuses an installed copy,
before any training, with an error that names the folder and what to do."""

from __future__ import annotations

from pathlib import Path

import pytest

from tactofind.cli import main
from tactofind_policies import learned
from tactofind_policies.encoder import weights
from tactofind_policies.shipping import ShipError, checkout_folder, installed_copy

TINY_RL = ["bench", "rl", "--task", "Localize-v1", "--algo", "maskable_ppo", "--steps", "16",
           "--seeds", "1", "--eval-episodes", "1", "--n-envs", "1", "--curve-points", "0",
           "--object-set", "primitives", "--max-episode-steps", "3", "--num-objects", "1",
           "--no-progress", "--ship"]


def _package(root: Path, *, checkout: bool) -> Path:
    """A copy of tactofind_policies under ``root``: in a checkout (beside a pyproject.toml)
    or installed (under site-packages); returns its agents folder."""
    base = root / ("checkout" if checkout else "lib/python3.11/site-packages")
    (base / "tactofind_policies" / "encoder" / "weights").mkdir(parents=True)
    for init in ("tactofind_policies", "tactofind_policies/encoder"):
        (base / init / "__init__.py").write_text("")
    if checkout:
        (base / "pyproject.toml").write_text("[project]\nname = 'tactofind'\n")
    return base / "tactofind_policies" / "agents"


def test_the_real_package_is_a_checkout():
    assert installed_copy(learned.AGENTS_DIR) is None
    assert checkout_folder(weights.WEIGHTS_DIR, "x") == weights.WEIGHTS_DIR.resolve()


def test_a_checkout_is_shipped_into_and_an_installed_copy_refused(tmp_path):
    agents = _package(tmp_path, checkout=True)
    assert checkout_folder(agents, "tactofind bench rl --ship") == agents.resolve()
    installed = _package(tmp_path, checkout=False)
    assert "site-packages" in installed_copy(installed)
    with pytest.raises(ShipError, match="pip install -e") as error:
        checkout_folder(installed, "tactofind bench rl --ship")
    assert str(installed.resolve()) in str(error.value)
    # a package folder with no pyproject.toml beside it (a wheel unpacked elsewhere)
    (tmp_path / "checkout" / "pyproject.toml").unlink()
    assert "holds no pyproject.toml" in installed_copy(agents)


def test_bench_rl_ship_refuses_an_installed_package_before_training(tmp_path, monkeypatch,
                                                                    capsys):
    installed = _package(tmp_path, checkout=False)
    monkeypatch.setattr(learned, "AGENTS_DIR", installed)
    argv = [*TINY_RL, "--out", str(tmp_path / "out"), "--log-dir", str(tmp_path / "runs")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert str(installed.resolve()) in err and "pip install -e" in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "runs").exists()  # nothing ran
    assert main([*TINY_RL, "--log-dir", ""]) == 2  # and no model kept to ship
    assert "--log-dir" in capsys.readouterr().err


def test_bench_rl_ships_into_the_checkouts_agents_folder(tmp_path, monkeypatch):
    agents = _package(tmp_path, checkout=True)
    monkeypatch.setattr(learned, "AGENTS_DIR", agents)
    argv = [*TINY_RL, "--out", str(tmp_path / "out"), "--log-dir", str(tmp_path / "runs")]
    assert main(argv) == 0
    assert (agents / "localize_primitive.zip").is_file()
    assert (agents / "localize_primitive.json").is_file()


def test_encoder_train_ship_refuses_an_installed_package_before_training(tmp_path, monkeypatch,
                                                                         capsys):
    installed = _package(tmp_path, checkout=False).parent / "encoder" / "weights"
    monkeypatch.setattr(weights, "WEIGHTS_DIR", installed)
    monkeypatch.setattr(weights, "DEFAULT_WEIGHTS", installed / "encoder.pt")
    assert main(["encoder", "train", "--data", str(tmp_path / "no-data"), "--ship"]) == 2
    err = capsys.readouterr().err
    assert str(installed.resolve()) in err and "pip install -e" in err
