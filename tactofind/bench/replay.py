"""Do a table's records still hold at this commit? Re-run some of them and compare.

Rows of the published tables are measured over many sessions, each record stamped with the
commit it ran at. A scene is deterministic on one machine (seeded resets, one torch thread per
worker, a fixed float order), so re-running a recorded scene at another commit gives the
identical record unless something it depends on changed: the world, the policy, the encoder.
``tactofind bench replay`` re-runs a few recorded scenes of every row and compares the fields
the record holds (fields added to records since are listed, not compared: the published table
was rendered without them).

What a replay can and cannot say: a change that touches most scenes (the world's physics, a
sensing default, the scene generator) shows in the first replayed scene. A change that touches
few scenes can pass unseen: the pooled encoder of cf24138 changed 41 of the 200 records of
the full-retrieval table's main row, which 2 replays per row miss two times in three (0.8 squared). So a row
whose inputs are known to have changed since its commit (it uses the encoder, the encoder
changed) is re-measured whatever its replays say; replay finds the changes nobody knew of.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tactofind.bench.provenance import measured_at_summary
from tactofind.bench.records import plain, without_timing
from tactofind.bench.runner import Timed
from tactofind.bench.stats import table_head, table_row

SHOWN_DIGITS = 10  # significant digits of a differing float in the report
DRIFT = 1e-6  # relative: floats this close, all else equal, differ by rounding only


def replay_seeds(seeds: list[int], per_row: int) -> list[int]:
    """``per_row`` of the recorded ``seeds`` spread evenly from the first to the last."""
    seeds = sorted(set(seeds))
    if per_row >= len(seeds):
        return seeds
    picks = np.linspace(0, len(seeds) - 1, per_row).round().astype(int)
    return [seeds[i] for i in dict.fromkeys(picks.tolist())]


def table_options(table, config: dict, path: Path) -> dict:
    """The run options (such as the encoder table's ``weights``) in a records file's config;
    a ValueError when the file was written by another version of the table."""
    fixed = {"table": table.NAME, **getattr(table, "CONFIG", {})}
    mismatched = {k: (config.get(k), v) for k, v in fixed.items() if config.get(k) != v}
    if mismatched:
        raise ValueError(f"{path}: its records were run with another configuration of the "
                         f"{table.NAME} table (recorded, now: {mismatched}); they cannot be replayed")
    return {k: v for k, v in config.items() if k not in fixed}


def differences(recorded: dict, replayed: dict) -> list[str]:
    """``field: recorded -> replayed`` for every recorded field (timing and the commit aside)
    that differs."""
    recorded, replayed = plain(without_timing(recorded)), plain(replayed)
    return [f"{k}: {_short(v)} -> {_short(replayed.get(k))}"
            for k, v in recorded.items() if v != replayed.get(k)]


def added_fields(recorded: dict, replayed: dict) -> list[str]:
    """Fields the replay has and the record lacks: records gained them since."""
    return [k for k in without_timing(replayed) if k not in recorded]


def _short(value):
    if isinstance(value, float):
        return float(f"{value:.{SHOWN_DIGITS}g}")
    if isinstance(value, list):
        return [_short(v) for v in value]
    return value


def _close(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or abs(a - b) <= DRIFT * max(abs(a), abs(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def drift_only(recorded: dict, replayed: dict) -> bool:
    """True when every compared field is equal or, for floats (also inside lists), within
    DRIFT (relative): the same outcome from a trajectory moved by rounding (such as another
    summation order)."""
    recorded, replayed = plain(without_timing(recorded)), plain(replayed)
    return all(_close(v, replayed.get(k)) for k, v in recorded.items())


def replay_table(table, records_path: str | Path, per_row: int, pool) -> list[dict]:
    """Re-run ``per_row`` recorded scenes of every row of ``records_path`` (a NAME.json).

    Returns one entry per recorded row, in the file's order: ``row``, ``recorded`` (scenes in
    the file), ``replayed``, ``identical``, ``drift`` (replays that differ by float rounding only,
    ``drift_only``), ``measured_at``, ``differences`` (the first differing scene's fields),
    ``added`` (fields the replays have and the records lack) and ``in_table`` (False for a
    row the table no longer has: it cannot be replayed, so it cannot hold)."""
    path = Path(records_path)
    data = json.loads(path.read_text())
    options = table_options(table, data.get("config", {}), path)
    by_row: dict[str, list[dict]] = {}
    for record in data.get("records", {}).values():
        by_row.setdefault(record["row"], []).append(record)
    jobs, results = [], []
    for row, records in by_row.items():
        entry = {"row": row, "recorded": len(records), "replayed": 0, "identical": 0, "drift": 0,
                 "measured_at": measured_at_summary(records) or "unrecorded",
                 "differences": [], "added": [], "in_table": row in table.ROWS}
        results.append(entry)
        if not entry["in_table"]:
            continue
        by_seed = {r["seed"]: r for r in records}
        for seed in replay_seeds(list(by_seed), per_row):
            unit = table.units(1, seed, rows=(row,), **options)[0]
            jobs.append((entry, by_seed[seed], unit))
    for i, replayed in pool.imap_unordered(Timed(table.run_unit), [unit for *_, unit in jobs]):
        entry, recorded, _ = jobs[i]
        diff = differences(recorded, replayed)
        entry["replayed"] += 1
        entry["identical"] += not diff
        entry["drift"] += bool(diff) and drift_only(recorded, replayed)
        entry["added"] = list(dict.fromkeys([*entry["added"], *added_fields(recorded, replayed)]))
        if diff and not entry["differences"]:
            entry["differences"] = [f"seed {recorded['seed']}: " + "; ".join(diff[:4])]
    return results


def verdict(entry: dict) -> str:
    if not entry["in_table"]:
        return "no longer a row of the table"
    if entry["replayed"] and entry["identical"] == entry["replayed"]:
        return "identical"
    if entry["replayed"] and entry["identical"] + entry["drift"] == entry["replayed"]:
        return f"identical but for float rounding (within {DRIFT:g})"
    return "changed: re-measure"


def render(results: dict[str, list[dict]]) -> list[str]:
    """Markdown: a row per (table, row) with its replay counts and verdict."""
    lines = table_head("table", "row", "scenes recorded", "replayed", "identical",
                       "float drift only", "measured at", "verdict")
    for name, entries in results.items():
        lines += [table_row(name, e["row"], e["recorded"], e["replayed"], e["identical"],
                            e["drift"], e["measured_at"], verdict(e)) for e in entries]
    changed = [(name, e) for name, entries in results.items() for e in entries if e["differences"]]
    if changed:
        lines += ["", "First difference per row that differs (recorded -> replayed):", ""]
        lines += [f"- {name}, {e['row']}, {e['differences'][0]}" for name, e in changed]
    added = [(name, e) for name, entries in results.items() for e in entries if e["added"]]
    if added:
        lines += ["", "Fields records gained since they were measured (not compared):", ""]
        lines += [f"- {name}, {e['row']}: {', '.join(e['added'])}" for name, e in added]
    return lines
