"""Per-scene records: ``NAME.json`` and its journal, so an interrupted run resumes where it stopped."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from tactofind_envs.atomic import atomic_write

# Fields that may differ between runs of the same seeds: timings (also any ``*_wall``, such as
# the twin's per-episode seconds), and the commit and world fingerprint a record was measured
# at (``run_table`` stamps them on every new record).
TIMING_FIELDS = ("wall", "cpu", "commit", "world")
SAVE_EVERY_S = 5.0


def unit_key(unit: dict) -> str:
    return f"{unit['row']}|{unit['seed']}"


def is_timing(key: str) -> bool:
    return key in TIMING_FIELDS or key.endswith("_wall")


def without_timing(record: dict) -> dict:
    return {k: v for k, v in record.items() if not is_timing(k)}


def failed(record: dict) -> bool:
    """Whether the scene's reset or a step raised a PhysicsError (the simulation diverged)."""
    return "physics_error" in record


def scored(records: list[dict]) -> list[dict]:
    """The records a table reports: every scene, a failed one (``failed``) counted as a
    failure. Its rates (each key the other records hold a bool in) are False; its other
    metrics are missing (NaN numbers, "unknown" names, empty lists), so means leave it out."""
    kinds: dict[str, object] = {}
    for record in records:
        if not failed(record):
            for key, value in record.items():
                kinds.setdefault(key, value)
    blank = {bool: False, int: math.nan, float: math.nan, str: "unknown", list: [], dict: {}}
    out = []
    for record in records:
        if failed(record):
            filled = {"is_success": False,
                      **{k: blank.get(type(v), None) for k, v in kinds.items()}}
            record = {**filled, **record}
        out.append(record)
    return out


def failed_count(records: list[dict]) -> int:
    return sum(failed(r) for r in records)


def scene_count(records: list[dict]) -> str:
    """A table's scene count: ``40``, or ``40 (1 diverged, counted as failed)``."""
    bad = failed_count(records)
    return f"{len(records)}" + (f" ({bad} diverged, counted as failed)" if bad else "")


def physics_error_lines(records: list[dict]) -> list[str]:
    """A provenance line naming the scenes whose simulation diverged (counted as failures)."""
    bad = [r for r in records if failed(r)]
    if not bad:
        return []
    return [f"- counted as failures, the simulation diverged (PhysicsError): {len(bad)} "
            "scene(s): " + "; ".join(f"{r['row']} seed {r['seed']} ({r['physics_error']})"
                                     for r in bad)]


def plain(value):
    """JSON-ready: numpy scalars and arrays to Python numbers and lists."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def without_task_versions(value):
    """``value`` (a records file's config) with every TactoFind task id's version dropped
    (``TactoFind/Localize-v0`` -> ``TactoFind/Localize``): two configs equal under it describe
    the same table of two versions of its task."""
    if isinstance(value, dict):
        return {k: without_task_versions(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [without_task_versions(v) for v in value]
    if isinstance(value, str) and value.startswith("TactoFind/") and "-v" in value:
        return value.rsplit("-v", 1)[0]
    return value


class RecordStore:
    """``NAME.json`` (``{"table", "config", "records": {key: record}}``) plus its journal
    ``NAME.json.partial`` (one JSON line appended per finished unit)."""

    def __init__(self, path: Path, table: str, config: dict, fresh: bool = False):
        self.path = Path(path)
        self.journal = self.path.with_name(self.path.name + ".partial")
        self.table, self.config = table, plain(config)
        self.records: dict[str, dict] = {}
        self.other_configs: list[dict] = []  # configs of records ignored for not matching
        self._saved_at = 0.0
        if fresh:
            self.journal.unlink(missing_ok=True)
        else:
            self._load()

    def _load(self) -> None:
        if self.path.is_file():
            try:
                data = json.loads(self.path.read_text())
            except ValueError:
                data = {}
            if data.get("table") == self.table and data.get("config") == self.config:
                self.records.update(data.get("records", {}))
            elif data.get("table") == self.table and data.get("records"):
                self.other_configs.append(data.get("config"))
        if self.journal.is_file():
            for line in self.journal.read_text().splitlines():
                try:
                    entry = json.loads(line)
                except ValueError:  # a line cut short by a kill: that unit runs again
                    continue
                if entry.get("config") == self.config:
                    self.records[entry["key"]] = entry["record"]
                elif entry.get("config") not in self.other_configs:
                    self.other_configs.append(entry.get("config"))

    def add(self, key: str, record: dict) -> None:
        record = plain(record)
        self.records[key] = record
        line = json.dumps({"key": key, "config": self.config, "record": record}) + "\n"
        fd = os.open(self.journal, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line.encode())  # one write of one line: whole or cut, never mixed
        finally:
            os.close(fd)
        if time.monotonic() - self._saved_at > SAVE_EVERY_S:
            self.save()

    def save(self, keys: list[str] | None = None) -> None:
        records = self.records if keys is None else {k: self.records[k] for k in keys}
        atomic_write(self.path, json.dumps({"table": self.table, "config": self.config,
                                            "records": records}, indent=1) + "\n")
        self._saved_at = time.monotonic()

    def finish(self, keys: list[str]) -> None:
        """Write the records (this run's units, ``keys``, first; then every other record of
        the same configuration, such as another ``--rows`` run into the same folder) and drop
        the journal. Records of other units are kept: a run on some rows must not erase the
        rows an earlier run measured there."""
        others = sorted(k for k in self.records if k not in set(keys))
        self.save([*keys, *others])
        self.journal.unlink(missing_ok=True)
