"""The user's own meshes: a folder of OBJ/STL/PLY/GLB/OFF files, or one sub-folder per object.

:func:`load_user_set` (what ``object_set=FOLDER`` calls) imports the folder on first use with
:func:`tactofind_envs.objects.builder.importer.import_folder`: every mesh is read, repaired when
it is not watertight, optionally rescaled so its largest dimension equals ``rescale`` metres,
and decomposed in isolated worker processes with a time limit and a fallback chain; the result
is cached (:mod:`tactofind_envs.objects.cache`; location ``$TACTOFIND_CACHE``, else
``$XDG_CACHE_HOME/tactofind``, else ``~/.cache/tactofind``), so a second load costs a JSON read
per object. Files with no usable geometry are refused: :class:`MeshError` names each file and
its reason (``tactofind objects import FOLDER`` writes the same as a report instead).
"""

from __future__ import annotations

from pathlib import Path

from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.objects.builder.importer import import_folder
from tactofind_envs.objects.errors import MeshError


def load_user_set(object_set: str | Path, rescale: float | None = None, split: str = "user",
                  progress: bool = True, **import_options) -> list[ObjectAsset]:
    """Assets for every object in the user's folder, importing (once) what is not cached.

    User objects are not split: each gets ``split="user"`` and ``family="user"``; ``split`` is
    accepted for signature symmetry with the committed set and otherwise ignored.
    ``import_options`` (``jobs``, ``timeout``, ``decomposer``) go to ``import_folder``. Raises
    MeshError naming every file that was refused or failed (after importing the others).
    """
    del split
    result = import_folder(object_set, rescale=rescale, progress=progress, **import_options)
    bad = [r for r in result.reports if not r.usable]
    if bad:
        lines = "\n".join(f"  {r.files[0]}: {r.status}: {r.reason}" for r in bad)
        raise MeshError(f"object_set={str(object_set)!r}: {len(bad)} of {len(result.reports)} "
                        f"meshes cannot be used (remove them, or run `tactofind objects import "
                        f"{object_set}` for a report):\n{lines}")
    return result.assets


__all__ = ["load_user_set"]
