"""What every benchmark table shares: mean +- SE, provenance, resumable per-scene records, the runner.

A table module (``localization``, ``interaction``, ``encoder``, ``retrieval``) defines

- ``NAME`` and ``units(scenes, seed_start, **options) -> list[dict]``: one unit per (row, seed),
  each a plain dict with at least ``row`` and ``seed``;
- ``run_unit(unit) -> dict``: the per-scene record (``seed``, ``row``, ``is_success``, the
  table's metrics, and ``wall``; ``run_table`` adds ``cpu``: these two are the timing fields),
  a module-level function so that worker processes and Ray tasks can import it;
- ``render(records, units) -> list[str]``: the Markdown table, computed from the records only.

``run_table`` maps ``run_unit`` over the units on a ``tactofind.jobs`` pool and keeps
``DIR/NAME.json`` (the records, rewritten atomically every few seconds) and a journal
``DIR/NAME.json.partial`` (one JSON line appended per finished unit) up to date, so an
interrupted run resumes where it stopped; ``DIR/NAME.md`` is written when every unit is done.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from scipy import stats

from tactofind_envs.atomic import atomic_write
from tactofind_policies.base import run_episode  # the one episode loop

# rad, the deflection guard of the ablation rows ("..., deflection guard"): a probe also stops
# when a finger joint leaves its start by this much (an unsensed servo box presses on an
# object). Chosen on development seeds 100..119 of Localize-v0 (3 objects): free descents
# deflect 0.017 rad, servo-box presses 0.08-1.2 rad.
DEFLECTION_GUARD = 0.04

# rad, the squeeze of the ablation rows ("..., firm squeeze"): every J1 squeezed this far past
# first contact (1.8 N m) instead of the adaptive 0.12..0.24 rad. Chosen on development seeds
# 600,000..600,199 of Grasp-v0 (val split): lifted 76.0 % adaptive, 84.0 % adaptive up to
# 0.36 rad, 89.5 % at 0.36 fixed, 88.5 % at 0.36 up to 0.48.
GRASP_SQUEEZE = 0.36

# Fields that may differ between runs of the same seeds: timings, and the commit a record was
# measured at (``run_table`` stamps it on every new record).
TIMING_FIELDS = ("wall", "cpu", "commit")
PACKAGES = ("mujoco", "gymnasium", "numpy", "scipy", "scikit-learn", "torch")
SAVE_EVERY_S = 5.0
UNIT_SELECTORS = ("rows",)  # run_table options that choose units without changing records

__all__ = ["TIMING_FIELDS", "commit", "fmt_mean_se", "mean_se", "provenance", "run_episode",
           "run_table", "scripted_episode", "unit_key", "without_timing"]


def scripted_episode(env_id: str, variant: str, seed: int, **env_kwargs) -> tuple:
    """One scripted episode of a table's unit, in a fresh env: ``(final info, steps, wall s,
    env, policy)``. The env is closed; its ``unwrapped.config`` and the policy stay readable."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401  (registers the ids in a fresh worker)
    from tactofind_policies import scripted_policy

    env = gym.make(env_id, **env_kwargs)
    try:
        policy = scripted_policy(env, variant)
        start = time.perf_counter()
        info, steps = run_episode(env, policy, seed)
        wall = time.perf_counter() - start
    finally:
        env.close()
    return info, steps, wall, env, policy


# -- statistics ----------------------------------------------------------------------------
def mean_se(values) -> tuple[float, float]:
    """Mean and standard error of the mean (``scipy.stats.sem``) of the finite values;
    NaN for an empty list, SE NaN for a single value."""
    values = np.asarray(values, float).ravel()
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return float("nan"), float("nan")
    se = float(stats.sem(values)) if len(values) > 1 else float("nan")
    return float(values.mean()), se


def fmt_mean_se(values, scale: float = 1.0, digits: int = 1, unit: str = "") -> str:
    """'12.3 ± 0.4 unit' (values times ``scale``); '-' when there are none."""
    mean, se = mean_se(np.asarray(values, float) * scale)
    if not math.isfinite(mean):
        return "-"
    se_txt = f" ± {se:.{digits}f}" if math.isfinite(se) else ""
    return f"{mean:.{digits}f}{se_txt}{(' ' + unit) if unit else ''}"


# -- provenance ----------------------------------------------------------------------------
def metric_cells(records: list[dict], columns) -> str:
    """``| a | b | ...`` cells of mean ± SE, one per (record key, scale, digits, unit)."""
    return " | ".join(fmt_mean_se([r[key] for r in records], scale, digits, unit)
                      for key, scale, digits, unit in columns)


def target_family(info: dict) -> str:
    """The target's object family from an episode's final info ("unknown" after a physics
    error, whose info carries no ground truth)."""
    if "families" not in info or "target_index" not in info:
        return "unknown"
    return info["families"][info["target_index"]]


def family_rates(records: list[dict], key: str = "is_success", family_key: str = "family") -> list[str]:
    """Markdown rows ``| family | rate | n |`` of ``key`` per ``record[family_key]``."""
    groups: dict[str, list] = {}
    for record in records:
        groups.setdefault(record[family_key], []).append(record[key])
    return [f"| {family} | {fmt_mean_se(groups[family], 100, 1, '%')} | {len(groups[family])} |"
            for family in sorted(groups)]


def select_rows(all_rows, rows) -> tuple:
    """The table's rows among ``rows`` (default: all of them); a ValueError when ``rows``
    names none of them (``--rows`` may list rows of several tables)."""
    if not rows:
        return tuple(all_rows)
    chosen = tuple(row for row in all_rows if row in rows)
    if not chosen:
        raise ValueError(f"none of the rows {sorted(rows)} is in this table; rows: {list(all_rows)}")
    return chosen


def commit() -> str:
    """The checked-out commit (with ``+dirty`` when tracked files differ), or 'unknown'."""
    root = Path(__file__).resolve().parents[2]
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                             text=True, check=False).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return "unknown"
    return (sha + ("+dirty" if dirty else "")) if sha else "unknown"


def _version(package: str) -> str | None:
    try:
        return version(package)
    except PackageNotFoundError:
        return None


# Widest first. The widest a CPU has names the code paths numpy, OpenBLAS and MuJoCo may take
# at run time; results computed on different paths can differ in the last bits.
SIMD_FLAGS = ("avx512f", "avx2", "fma", "sse4_2")


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's model name and widest SIMD extension (from /proc/cpuinfo where there is one),
    else the architecture: records computed on different CPUs may differ in rounding."""
    try:
        info = cpuinfo.read_text()
    except OSError:
        return platform.processor() or platform.machine()
    first: dict[str, str] = {}  # every core repeats its block: the first one answers
    for line in info.splitlines():
        key, _, value = line.partition(":")
        first.setdefault(key.strip(), value.strip())
    flags = set(first.get("flags", "").split())
    widest = next((flag for flag in SIMD_FLAGS if flag in flags), "no SIMD flags listed")
    return f"{platform.machine()}, {first.get('model name', platform.machine())}, {widest}"


def provenance(seeds: str, wall: float, workers: str, extra_packages: tuple = ()) -> list[str]:
    """Markdown bullet lines: command, seeds, commit, versions, machine, workers, wall time."""
    packages = ", ".join(f"{p} {v}" for p in (*PACKAGES, *extra_packages)
                         if (v := _version(p)) is not None)
    cpu = cpu_model()
    return [
        f"- command: `{shlex.join(sys.argv)}`",
        f"- seeds: {seeds}",
        f"- commit: {commit()}",
        f"- versions: Python {platform.python_version()}, {packages}",
        f"- machine: {platform.node()} ({cpu}, {platform.system()}, {os.cpu_count()} CPUs)",
        f"- workers: {workers}",
        f"- wall time: {wall:.0f} s",
    ]


# -- records -------------------------------------------------------------------------------
class Timed:
    """``run_unit`` plus ``cpu``: the CPU seconds the unit's process spent on it (a timing field,
    beside the table's own ``wall``), so a busy machine shows in the records."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, unit: dict) -> dict:
        from tactofind_envs.controllers import PhysicsError

        start = time.process_time()
        try:
            record = self.fn(unit)
        except PhysicsError as error:  # the simulator diverged: kept, counted and named
            record = {"row": unit["row"], "seed": unit["seed"], "physics_error": str(error)}
        return {**record, "cpu": time.process_time() - start}


def measured_at_summary(records: list[dict]) -> str:
    """The commits the records were measured at, per row when rows differ; "" when none
    carries one (records written before run_table stamped them)."""
    by_commit: dict[str, list[str]] = {}
    for row in dict.fromkeys(r["row"] for r in records):
        commits = sorted({r.get("commit", "unrecorded") for r in records if r["row"] == row})
        by_commit.setdefault(", ".join(commits), []).append(row)
    if set(by_commit) <= {"unrecorded"}:
        return ""
    if len(by_commit) == 1:
        return next(iter(by_commit))
    return "; ".join(f"{commits} (rows: {', '.join(rows)})" for commits, rows in by_commit.items())


def _with_measured_at(lines: list[str], measured_at: str) -> list[str]:
    if not measured_at:
        return lines
    return [f"{line}; the records were measured at {measured_at}" if line.startswith("- commit:")
            else line for line in lines]


def measured(records: list[dict]) -> list[dict]:
    """The records a table reports: those whose scene did not end in a PhysicsError."""
    return [r for r in records if "physics_error" not in r]


def physics_error_lines(records: list[dict]) -> list[str]:
    """A provenance line naming the scenes left out because the simulation diverged."""
    failed = [r for r in records if "physics_error" in r]
    if not failed:
        return []
    return [f"- left out, the simulation diverged (PhysicsError): {len(failed)} scene(s): "
            + "; ".join(f"{r['row']} seed {r['seed']} ({r['physics_error']})" for r in failed)]


def unit_key(unit: dict) -> str:
    return f"{unit['row']}|{unit['seed']}"


def without_timing(record: dict) -> dict:
    return {k: v for k, v in record.items() if k not in TIMING_FIELDS}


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


class RecordStore:
    """``NAME.json`` (``{"table", "config", "records": {key: record}}``) plus its journal."""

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


def render_table(table, out: str | Path, sources: tuple = (), measured_at: str | None = None,
                 **options) -> Path:
    """Write ``out/NAME.md`` (and a complete ``NAME.json``) from every record already written
    for the table there and in ``sources`` (other output folders of runs of the same table),
    whatever their row and seed counts: for runs that were stopped, or split over processes."""
    out = Path(out)
    config = {"table": table.NAME, **getattr(table, "CONFIG", {}),
              **{k: v for k, v in options.items() if k not in UNIT_SELECTORS}}
    store = RecordStore(out / f"{table.NAME}.json", table.NAME, config)
    stores = [store] + [RecordStore(Path(folder) / f"{table.NAME}.json", table.NAME, config)
                        for folder in sources]
    for other in stores:
        if other.other_configs:  # rendering would silently drop them from out's table
            raise ValueError(
                f"{other.path} holds records run with another configuration "
                f"{other.other_configs[0]}, not {store.config}: render with the options "
                f"they were run with (e.g. the same --weights), or remove them first")
    for other in stores[1:]:
        store.records.update(other.records)
    keys = sorted(store.records, key=lambda k: (store.records[k]["row"], store.records[k]["seed"]))
    store.finish(keys)
    records = [store.records[k] for k in keys]
    counts: dict[str, list[int]] = {}
    for record in records:
        counts.setdefault(record["row"], []).append(record["seed"])
    seeds = "; ".join(f"{row}: {len(s)} scenes, seeds {min(s)}..{max(s)}" for row, s in counts.items())
    wall = sum(r.get("wall", 0.0) for r in records)
    lines = table.render(measured(records), []) + ["", *provenance(
        seeds, wall, "rendered from the records of earlier runs (wall time: their sum)",
        getattr(table, "EXTRA_PACKAGES", ())), *physics_error_lines(records)]
    lines = _with_measured_at(lines, measured_at or measured_at_summary(records))
    return atomic_write(out / f"{table.NAME}.md", "\n".join(lines) + "\n")


def run_table(table, scenes: int, seed_start: int, pool, out: str | Path, progress: bool = True,
              fresh: bool = False, **options) -> dict:
    """Run (or resume) one table; returns ``{"markdown", "json", "records", "ran", "wall"}``."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    units = table.units(scenes, seed_start, **options)
    # What the records depend on; options that only pick units (a subset of rows) are left
    # out, so a run on more rows reuses the records of a run on fewer.
    config = {"table": table.NAME, **getattr(table, "CONFIG", {}),
              **{k: v for k, v in options.items() if k not in UNIT_SELECTORS}}
    store = RecordStore(out / f"{table.NAME}.json", table.NAME, config, fresh=fresh)
    keys = [unit_key(u) for u in units]
    todo = [u for u, k in zip(units, keys, strict=True) if k not in store.records]
    start = time.perf_counter()
    run_at = commit()
    bar = tqdm(total=len(units), initial=len(units) - len(todo), desc=table.NAME, unit="scene",
               disable=not progress)
    try:
        for i, record in pool.imap_unordered(Timed(table.run_unit), todo):
            store.add(unit_key(todo[i]), {**record, "commit": run_at})
            bar.update(1)
    finally:
        bar.close()
        store.save()
    wall = time.perf_counter() - start
    store.finish(keys)
    records = [store.records[k] for k in keys]
    seeds = f"{seed_start}..{seed_start + scenes - 1} per row"
    resumed = len(units) - len(todo)
    lines = table.render(measured(records), units) + ["", *provenance(
        seeds, wall, pool.describe() + (f"; {resumed} of {len(units)} scenes resumed from "
                                        "earlier records" if resumed else ""),
        getattr(table, "EXTRA_PACKAGES", ())), *physics_error_lines(records)]
    if resumed:  # resumed records may come from an earlier commit
        lines = _with_measured_at(lines, measured_at_summary(records))
    md = atomic_write(out / f"{table.NAME}.md", "\n".join(lines) + "\n")
    return {"markdown": md, "json": store.path, "records": records, "ran": len(todo), "wall": wall}


def single_threaded() -> None:
    """One torch thread per worker: the workers are the parallelism, and a fixed thread count
    keeps float reductions (hence every argmax) the same on every backend."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)
