"""Where ``--ship`` writes: the source checkout's package folder, never an installed copy.

``tactofind bench rl --ship`` (an agent into ``tactofind_policies/agents/``) and
``tactofind encoder train --ship`` (the default weights into
``tactofind_policies/encoder/weights/``) change what the package ships, so they write into the
package as it sits in a source checkout, where the change can be committed. A copy of the
package that pip installed (a non-editable install, under ``site-packages``) is refused before
any work is done: a file written there would vanish at the next install and ship to nobody.
"""

from __future__ import annotations

from pathlib import Path

INSTALL_FOLDERS = ("site-packages", "dist-packages")  # where pip and distributions install


class ShipError(RuntimeError):
    """``--ship`` cannot write into this copy of the package."""


def package_root(folder: Path) -> Path:
    """The top-level package folder that holds ``folder`` (the outermost folder above it, or
    itself, with an ``__init__.py``); ShipError when none does."""
    folder = Path(folder).resolve()
    inside = [p for p in (folder, *folder.parents) if (p / "__init__.py").is_file()]
    if not inside:
        raise ShipError(f"{folder} is not inside a Python package")
    top = inside[0]
    while (top.parent / "__init__.py").is_file():
        top = top.parent
    return top


def installed_copy(folder: Path) -> str | None:
    """Why ``folder`` is in an installed copy of its package (under ``site-packages`` or
    ``dist-packages``, or in a package whose parent folder holds no ``pyproject.toml``), or
    None when it is in a source checkout."""
    root = package_root(folder)
    under = [part for part in root.parts if part in INSTALL_FOLDERS]
    if under:
        return f"the package {root} lies under {under[-1]}"
    if not (root.parent / "pyproject.toml").is_file():
        return f"{root.parent} holds no pyproject.toml"
    return None


def checkout_folder(folder: Path, command: str) -> Path:
    """``folder``, a package folder that ``command`` ships into, when it lies in a source
    checkout; ShipError naming the folder and what to do when it lies in an installed copy."""
    folder = Path(folder).resolve()
    why = installed_copy(folder)
    if why:
        raise ShipError(
            f"{command} writes into the source checkout's package folder, but {folder} is in an "
            f"installed copy of the package ({why}). Clone the repository, install it editable "
            f"(`pip install -e .` in the checkout) and run {command} there; or leave out --ship "
            "and copy the file from the run's output yourself.")
    return folder
