"""Which objects an env draws from: the committed set's split, a user folder, or given assets."""

from __future__ import annotations

from collections.abc import Sequence

from tactofind_envs.objects import SPLITS, load_object_set
from tactofind_envs.world.primitives import default_primitives


def resolve_object_pool(object_split: str = "train", object_set=None) -> tuple:
    """The assets an env samples its scenes from.

    ``object_set`` may be None (use ``object_split`` of the committed set), ``"primitives"``
    (five primitive shapes, for quick tests), a path to the user's folder of meshes, or a
    sequence of asset objects (anything with the ObjectAsset interface).
    """
    if object_set is None:
        if object_split not in SPLITS:
            raise ValueError(f"object_split={object_split!r} is not one of {SPLITS}")
        pool = tuple(load_object_set(split=object_split))
    elif isinstance(object_set, str) and object_set == "primitives":
        pool = default_primitives()
    elif isinstance(object_set, (str, bytes)) or hasattr(object_set, "__fspath__"):
        pool = tuple(load_object_set(object_set=object_set))
    elif isinstance(object_set, Sequence):
        pool = tuple(object_set)
    else:
        raise ValueError(
            "object_set must be None, 'primitives', a folder path or a sequence of assets, "
            f"got {type(object_set).__name__}"
        )
    if not pool:
        raise ValueError(f"object_set={object_set!r} / object_split={object_split!r} holds no objects")
    return pool
