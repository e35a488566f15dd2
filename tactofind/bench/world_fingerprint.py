"""The world a result was measured in: a fingerprint of the code and data that decide results.

A published row holds for one world: the env code, the policies and their shipped weights, the
MuJoCo models and the object set (``WORLD_PATHS``). The fingerprint is a digest of those paths'
git trees, so a docs-only or benchmark-script commit keeps it and any change to them makes a
new one. Every record of a table carries the fingerprint it was measured under; a run resumes
only the records of the checked-out world, and :func:`stale_rows` names the published rows
measured in another.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

from tactofind.bench.provenance import REPO

WORLD_PATHS = ("tactofind_envs", "tactofind_policies", "xml", "meshes")
UNKNOWN = "unknown"  # outside a git checkout (an installed package): no fingerprint to compare
DIRTY = "+dirty"  # uncommitted changes under WORLD_PATHS: not a world anyone can check out


def _git(*args: str, repo: Path) -> str:
    return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True,
                          check=False).stdout.strip()


def world_fingerprint(repo: Path = REPO) -> str:
    """12 hex digits naming the git trees of ``WORLD_PATHS`` at HEAD, with ``+dirty`` when
    tracked or new files under them differ from HEAD; ``unknown`` outside a git checkout."""
    try:
        trees = [_git("rev-parse", f"HEAD:{path}", repo=repo) for path in WORLD_PATHS]
        if not all(trees):
            return UNKNOWN
        changed = _git("status", "--porcelain", "--", *WORLD_PATHS, repo=repo)
    except OSError:
        return UNKNOWN
    digest = hashlib.sha1(" ".join(trees).encode()).hexdigest()[:12]
    return digest + (DIRTY if changed else "")


def is_reproducible(fingerprint: str) -> bool:
    """A fingerprint someone else can check out: known and clean."""
    return fingerprint != UNKNOWN and not fingerprint.endswith(DIRTY)


def row_is_stale(records: dict, row: str, world: str | None) -> bool:
    """A row with records measured in another world than ``world`` (or before fingerprints);
    with no world (no record carries one) every row is."""
    return world is None or any(r.get("world") != world for r in records.values()
                                if r["row"] == row)


def stale_rows(results: Path, tables: tuple[str, ...], current: str | None = None) -> dict:
    """Per table of ``tables`` with records in ``results``, the rows not measured wholly in the
    world ``current`` (default: the checked-out one): ``{table: {row: fingerprints}}``, records
    from before fingerprints counted as ``unrecorded``."""
    current = current or world_fingerprint()
    stale: dict[str, dict[str, list[str]]] = {}
    for table in tables:
        path = Path(results) / f"{table}.json"
        if not path.exists():
            continue
        records = json.loads(path.read_text()).get("records", {})
        for row in dict.fromkeys(r["row"] for r in records.values()):
            if row_is_stale(records, row, current):
                stale.setdefault(table, {})[row] = sorted(
                    {r.get("world", "unrecorded") for r in records.values() if r["row"] == row})
    return stale


def world_line(records: list[dict]) -> str:
    """The provenance line naming the world fingerprints of a table's records."""
    worlds = sorted({r.get("world", "unrecorded") for r in records})
    current = world_fingerprint()
    note = "" if worlds == [current] else f" (checked out: {current}; rows of another are stale)"
    return f"- world: {', '.join(worlds) or 'no records'}{note}"
