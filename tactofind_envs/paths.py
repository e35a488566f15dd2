"""Where the model files live, in a source checkout and in an installed wheel.

The repository keeps MJCF in top-level ``xml/`` and the object set in ``meshes/``; the wheel ships
both inside the package as ``tactofind_envs/xml`` and ``tactofind_envs/meshes`` (see
pyproject.toml). Everything that needs a file asks this module.
"""

from __future__ import annotations

import os
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def _find(folder: str, marker: str) -> Path:
    candidates = [_PACKAGE_DIR / folder, _PACKAGE_DIR.parent / folder]
    for candidate in candidates:
        if (candidate / marker).exists():
            return candidate
    tried = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(f"cannot find the {folder}/ folder (looked for {marker} in {tried})")


def xml_dir() -> Path:
    """Folder holding dclaw.xml and scene.xml."""
    return _find("xml", "scene.xml")


def meshes_dir() -> Path:
    """Folder holding the committed object set and its catalog.json."""
    return _find("meshes", "catalog.json")


def scene_xml() -> Path:
    return xml_dir() / "scene.xml"


def cache_dir() -> Path:
    """User cache for decomposed user meshes: $TACTOFIND_CACHE, else ~/.cache/tactofind."""
    root = os.environ.get("TACTOFIND_CACHE")
    if root:
        return Path(root).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", str(Path.home() / ".cache"))
    return Path(base) / "tactofind"
