"""The contact sheet renders with MuJoCo offscreen (EGL on headless machines)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tactofind.cli import main
from tactofind_envs.objects import load_object_set


def _render_or_skip(asset, size):
    from tactofind_envs.objects.sheet import render_tile

    try:
        return render_tile(asset, size=size)
    except Exception as err:  # only a missing GL context is a reason to skip
        if "gl" in f"{type(err).__name__} {err}".lower():
            pytest.skip(f"offscreen rendering unavailable: {err}")
        raise


def test_tile_shows_the_object():
    tile = _render_or_skip(load_object_set(split="val")[0], 64)
    assert tile.shape == (64, 64, 3) and tile.std() > 5


def test_show_command_writes_a_sheet_of_the_split(tmp_path):
    _render_or_skip(load_object_set(split="val")[0], 32)
    out = tmp_path / "sheet.png"
    assert main(["objects", "show", "--split", "val", "--out", str(out), "--size", "48"]) == 0
    image = np.asarray(Image.open(out))
    n = len(load_object_set(split="val"))
    assert image.shape[0] * image.shape[1] >= n * 48 * 48
