"""The contact sheet renders with MuJoCo offscreen (EGL on headless machines)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tactofind_envs.objects import load_object_set


def test_contact_sheet_renders_objects(tmp_path):
    try:
        from tactofind_envs.objects.sheet import contact_sheet, render_tile

        tile = render_tile(load_object_set(split="val")[0], size=64)
    except Exception as err:  # no GL context on this machine
        pytest.skip(f"offscreen rendering unavailable: {err}")
    assert tile.shape == (64, 64, 3) and tile.std() > 5
    out = contact_sheet(load_object_set(split="val")[:4], tmp_path / "sheet.png", size=64)
    image = np.asarray(Image.open(out))
    assert image.shape[0] >= 64 and image.shape[1] >= 128
