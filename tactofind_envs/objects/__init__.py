"""The object set as the simulator loads it: the committed set's assets, or the user's meshes.

``load_object_set(split="train")`` returns the committed set's assets (from
``meshes/catalog.json``: :mod:`tactofind_envs.objects.catalog`); each :class:`ObjectAsset`
builds a MuJoCo spec of one jointless body (:mod:`tactofind_envs.objects.asset`). This part
needs only the core install. ``load_object_set(object_set="path/to/folder")`` imports the
user's own meshes on first use into the cache under ``$TACTOFIND_CACHE``
(:mod:`tactofind_envs.objects.cache`) with the offline builder,
:mod:`tactofind_envs.objects.builder` (the ``objects`` extra), which also builds the committed
set (``tactofind objects build``) and writes import reports (``tactofind objects import``).
"""

from __future__ import annotations

from tactofind_envs.objects.asset import ObjectAsset, StablePose
from tactofind_envs.objects.catalog import SPLIT_ROLES, SPLITS, committed_assets


def load_object_set(split: str = "train", object_set: str | None = None,
                    rescale: float | None = None) -> list[ObjectAsset]:
    """Assets of the committed set's ``split``, or of the user's folder ``object_set``.

    ``rescale`` (m) scales each user mesh so its largest dimension equals it; it applies to
    user meshes only (the committed set is already sized like the paper's objects).
    """
    if object_set is None:
        return committed_assets(split)
    from tactofind_envs.objects.builder.user import load_user_set

    return load_user_set(object_set, rescale=rescale, split=split)


__all__ = ["ObjectAsset", "StablePose", "SPLITS", "SPLIT_ROLES", "load_object_set"]
