"""A contact sheet of an object set, rendered offscreen with MuJoCo.

Each tile shows one object's visual mesh resting in its most probable stable pose on the table,
framed by its own size, with its name written underneath. Headless machines need
``MUJOCO_GL=egl`` set before mujoco is first imported (the ``tactofind`` command sets it when
unset, before it imports anything of the simulator).
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import mujoco
import numpy as np

from tactofind_envs.atomic import atomic_write
from tactofind_envs.extras import import_extra
from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.objects.builder.settle import table_scene

Image = import_extra("PIL.Image", "objects")
ImageDraw = import_extra("PIL.ImageDraw", "objects")

LABEL_H = 14


def render_tile(asset: ObjectAsset, size: int = 160) -> np.ndarray:
    """An RGB image (size x size) of the asset resting in its most probable pose."""
    spec = table_scene([asset.build_spec()])
    spec.visual.global_.offwidth = max(size, 640)
    spec.visual.global_.offheight = max(size, 480)
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    model = spec.compile()
    data = mujoco.MjData(model)
    pose = asset.stable_poses[0]
    data.qpos[:3] = [0.0, 0.0, pose.z]
    data.qpos[3:7] = pose.quat
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = [0.0, 0.0, pose.height / 2]
    camera.distance = 3.0 * max(pose.radius_xy, 0.6 * pose.height, 0.03)
    camera.azimuth, camera.elevation = 135.0, -30.0
    option = mujoco.MjvOption()
    option.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # world (0), visual (2); hide collision (3)
    with mujoco.Renderer(model, size, size) as renderer:
        renderer.update_scene(data, camera=camera, scene_option=option)
        return renderer.render().copy()


def _label(asset: ObjectAsset, size: int) -> str:
    """Name and mass, shortened to the tile (the default bitmap font is ~6 px a character)."""
    fit = max(size // 6, 6)
    label = f"{asset.name} {asset.mass * 1000:.0f}g"
    if len(label) <= fit:
        return label
    name = asset.name
    return name if len(name) <= fit else f"{name[:fit // 2]}~{name[-(fit - fit // 2 - 1):]}"


def contact_sheet(assets: list[ObjectAsset], out: Path, size: int = 160,
                  columns: int | None = None) -> Path:
    """Render every asset into one labelled grid PNG at ``out`` (written atomically)."""
    if not assets:
        raise ValueError("contact_sheet: no objects to render")
    from tqdm import tqdm

    cols = columns or math.ceil(math.sqrt(len(assets) * 1.5))
    rows = math.ceil(len(assets) / cols)
    sheet = Image.new("RGB", (cols * size, rows * (size + LABEL_H)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, asset in enumerate(tqdm(assets, desc="rendering", unit="obj")):
        r, c = divmod(i, cols)
        x, y = c * size, r * (size + LABEL_H)
        sheet.paste(Image.fromarray(render_tile(asset, size)), (x, y))
        draw.text((x + 3, y + size + 1), _label(asset, size), fill="black")
    buf = io.BytesIO()
    sheet.save(buf, format="PNG")
    atomic_write(Path(out), buf.getvalue())
    return Path(out)
