"""The contact sheet renders with MuJoCo offscreen (EGL on headless machines).

The tests skip only where no OpenGL backend can make a context (rendering disabled, or no
EGL/OSMesa/GLFW library or device); any other error while rendering fails them.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest
from PIL import Image

from tactofind.cli import main
from tactofind_envs.objects import load_object_set


def no_gl_reason() -> str | None:
    """Why MuJoCo cannot render offscreen here, or None when an OpenGL context works."""
    backend = os.environ.get("MUJOCO_GL", "")
    factory = getattr(mujoco, "GLContext", None)
    if factory is None:
        return f"MuJoCo rendering is disabled (MUJOCO_GL={backend!r})"
    try:
        context = factory(8, 8)
    except (ImportError, RuntimeError, OSError) as err:  # no backend library, display or device
        return f"no OpenGL context for MUJOCO_GL={backend!r}: {type(err).__name__}: {err}"
    try:
        context.make_current()
    except RuntimeError as err:
        return f"an OpenGL context for MUJOCO_GL={backend!r} cannot be made current: {err}"
    finally:
        context.free()
    return None


@pytest.fixture(scope="module")
def gl():
    reason = no_gl_reason()
    if reason is not None:
        pytest.skip(reason)


def test_tile_shows_the_object(gl):
    from tactofind_envs.objects.builder.sheet import render_tile

    tile = render_tile(load_object_set(split="val")[0], size=64)
    assert tile.shape == (64, 64, 3) and tile.dtype == np.uint8
    assert tile.std() > 5  # not a blank image


def test_show_command_writes_a_sheet_of_the_split(gl, tmp_path):
    out = tmp_path / "sheet.png"
    assert main(["objects", "show", "--split", "val", "--out", str(out), "--size", "48"]) == 0
    image = np.asarray(Image.open(out))
    n = len(load_object_set(split="val"))
    assert image.shape[0] * image.shape[1] >= n * 48 * 48
    assert image.std() > 5
