"""Optional parts of the suite and the pip extra that installs each.

A core install (``pip install tactofind``) has what the environments need: MuJoCo, Gymnasium,
NumPy, SciPy and scikit-learn. The rest comes with extras; a module that needs one imports its
packages through :func:`import_extra`, so a missing extra is a clear error naming it, never a
bare ImportError.
"""

from __future__ import annotations

import importlib
from types import ModuleType

EXTRAS = {
    "policies": "the scripted method, the touch encoder, RL training and the command line",
    "objects": "mesh import and object building (your own meshes, `tactofind objects`)",
    "dm": "the dm_env wrapper (tactofind_envs.dm_env)",
    "video": "videos of episodes",
    "ray": "Ray pools for long jobs (--backend ray)",
    "data": "episode datasets in Minari's format (`tactofind record`)",
    "docs": "the documentation build",
}


class MissingExtraError(ModuleNotFoundError):
    """A package of an optional part of the suite is not installed."""


def _missing(extra: str, package: str) -> MissingExtraError:
    return MissingExtraError(f"{EXTRAS[extra]} needs the package {package!r}, which the {extra!r} "
                             f"extra installs: pip install 'tactofind[{extra}]'", name=package)


def import_extra(module: str, extra: str) -> ModuleType:
    """``importlib.import_module(module)``, or MissingExtraError naming the extra to install."""
    if extra not in EXTRAS:
        raise ValueError(f"extra={extra!r} is not one of {sorted(EXTRAS)}")
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        raise _missing(extra, error.name) from error


def require(extra: str, modules: tuple[str, ...]) -> None:
    """Check (without importing them) that ``modules``, packages of ``extra``, are installed."""
    import importlib.util

    for module in modules:
        try:
            found = importlib.util.find_spec(module) is not None
        except ModuleNotFoundError:  # a dotted name whose parent is missing
            found = False
        if not found:
            raise _missing(extra, module)
