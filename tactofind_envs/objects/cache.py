"""The user-mesh cache: one folder per imported object, published whole or not at all.

Location: ``objects/`` under ``$TACTOFIND_CACHE`` when set, else ``$XDG_CACHE_HOME/tactofind``,
else ``~/.cache/tactofind`` (:func:`tactofind_envs.paths.cache_dir`). An entry is the folder
``<key>/`` (key: a hash of the mesh files' bytes, the rescale and :data:`CACHE_VERSION`) holding
``entry.json``, ``visual.obj`` and ``collision.obj``, or only ``entry.json`` for a refused file.

Consistency rules, so that no reader ever sees half an entry:

* an entry is built in ``.build-<key>-<random>/`` and renamed to ``<key>/`` only when every file
  is written and flushed (``entry.json`` last); readers look only for ``<key>/entry.json``;
* a builder holds ``.locks/<key>.lock`` (``flock``, released by the kernel when the process dies,
  ``kill -9`` included); a second process importing the same folder waits for the lock, then
  finds the finished entry and reuses it;
* build folders left by a killed builder are removed by the next holder of the lock.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from tactofind_envs.atomic import atomic_write
from tactofind_envs.objects.meshio import file_sha256

CACHE_VERSION = "v2"
ENTRY = "entry.json"


def cache_root() -> Path:
    """Where imported user meshes are cached: ``objects/`` in the suite's user cache."""
    from tactofind_envs.paths import cache_dir

    return cache_dir() / "objects"


def object_key(files: list[Path], rescale: float | None) -> str:
    """The cache key of one object: its files' content, the rescale and the cache version."""
    h = hashlib.sha256(CACHE_VERSION.encode())
    for f in files:
        h.update(file_sha256(f).encode())
    h.update(repr(None if rescale is None else round(float(rescale), 6)).encode())
    return h.hexdigest()[:24]


class EntryLock:
    """An exclusive, non-blocking lock on one key (an open file with ``flock``)."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)

    def acquire(self) -> bool:
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


class Cache:
    """Entries under ``root`` (default :func:`cache_root`)."""

    def __init__(self, root: Path | None = None):
        self.root = Path(root or cache_root())

    def path(self, key: str) -> Path:
        return self.root / key

    def entry(self, key: str) -> dict | None:
        """The published entry of ``key``, or None (never a partial one)."""
        try:
            return json.loads((self.root / key / ENTRY).read_text())
        except (FileNotFoundError, NotADirectoryError):
            return None

    def lock(self, key: str) -> EntryLock | None:
        """The key's lock if it is free now, else None (another process is building it)."""
        lock = EntryLock(self.root / ".locks" / f"{key}.lock")
        if lock.acquire():
            return lock
        lock.release()
        return None

    def new_build_dir(self, key: str) -> Path:
        """A fresh build folder for ``key`` (hold its lock); stale ones of the key are removed."""
        self.root.mkdir(parents=True, exist_ok=True)
        for stale in self.root.glob(f".build-{key}-*"):
            shutil.rmtree(stale, ignore_errors=True)
        return Path(tempfile.mkdtemp(prefix=f".build-{key}-", dir=self.root))

    def publish(self, key: str, build_dir: Path, entry: dict) -> Path:
        """Write ``entry.json`` into the build folder and rename it into place (hold the lock)."""
        atomic_write(build_dir / ENTRY, json.dumps(entry, indent=1, sort_keys=True) + "\n")
        os.chmod(build_dir, 0o755)  # mkdtemp makes 0700; the cache is for everyone
        target = self.root / key
        old = None
        if target.exists():  # replacing an entry (a rebuild with a longer time limit)
            old = Path(tempfile.mkdtemp(prefix=f".old-{key}-", dir=self.root))
            os.rename(target, old / key)
        os.rename(build_dir, target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return target


__all__ = ["Cache", "EntryLock", "cache_root", "object_key", "CACHE_VERSION"]
