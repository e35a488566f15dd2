"""The one runner of the benchmark tables: units on a ``tactofind.jobs`` pool, records kept.

A table module (``localization``, ``interaction``, ``encoder``, ``retrieval``, ``grasp``,
``twin``) defines

- ``NAME`` and ``units(scenes, seed_start, **options) -> list[dict]``: one unit per (row, seed),
  each a plain dict with at least ``row`` and ``seed``;
- ``run_unit(unit) -> dict``: the per-scene record (``seed``, ``row``, the table's metrics, and
  ``wall``; ``run_table`` adds ``cpu``: these two are the timing fields), a module-level
  function so that worker processes and Ray tasks can import it;
- ``render(records, units) -> list[str]``: the Markdown table, computed from the records only.

``run_table`` maps ``run_unit`` over the units and keeps ``DIR/NAME.json`` and its journal up
to date (``tactofind.bench.records.RecordStore``), so an interrupted run resumes where it
stopped; ``DIR/NAME.md`` is written when the run ends.
"""

from __future__ import annotations

import time
from pathlib import Path

from tactofind.bench.provenance import commit as checked_out_commit
from tactofind.bench.provenance import measured_at_summary, provenance, with_measured_at
from tactofind.bench.records import (
    RecordStore,
    physics_error_lines,
    plain,
    scored,
    unit_key,
    without_task_versions,
)
from tactofind.bench.world_fingerprint import world_fingerprint, world_line
from tactofind_envs.atomic import atomic_write
from tactofind_policies.base import run_episode  # the one episode loop

UNIT_SELECTORS = ("rows",)  # run_table options that choose units without changing records


def scripted_episode(env_id: str, variant: str, seed: int, **env_kwargs) -> tuple:
    """One scripted episode of a table's unit, in a fresh env: ``(final info, steps, wall s,
    env, policy)``. The env is closed; its ``unwrapped.config`` and the policy stay readable.
    A PhysicsError in a step (the env truncates with ``info["physics_error"]``) is raised
    here, as one in the reset is, so ``Timed`` records the scene as failed."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401  (registers the ids in a fresh worker)
    from tactofind_envs.world.controllers import PhysicsError
    from tactofind_policies import scripted_policy

    env = gym.make(env_id, **env_kwargs)
    try:
        policy = scripted_policy(env, variant)
        start = time.perf_counter()
        info, steps = run_episode(env, policy, seed)
        wall = time.perf_counter() - start
    finally:
        env.close()
    if "physics_error" in info:  # a step diverged: the scene fails as a diverged reset does
        raise PhysicsError(info["physics_error"])
    return info, steps, wall, env, policy


def target_family(info: dict) -> str:
    """The target's object family from an episode's final info ("unknown" after a physics
    error, whose info carries no ground truth)."""
    if "families" not in info or "target_index" not in info:
        return "unknown"
    return info["families"][info["target_index"]]


def select_rows(all_rows, rows) -> tuple:
    """The table's rows among ``rows`` (default: all of them); a ValueError when ``rows``
    names none of them (``--rows`` may list rows of several tables)."""
    if not rows:
        return tuple(all_rows)
    chosen = tuple(row for row in all_rows if row in rows)
    if not chosen:
        raise ValueError(f"none of the rows {sorted(rows)} is in this table; rows: {list(all_rows)}")
    return chosen


class Timed:
    """``run_unit`` plus ``cpu``: the CPU seconds the unit's process spent on it (a timing field,
    beside the table's own ``wall``), so a busy machine shows in the records."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, unit: dict) -> dict:
        from tactofind_envs.world.controllers import PhysicsError

        start = time.process_time()
        try:
            record = self.fn(unit)
        except PhysicsError as error:  # the simulator diverged: kept, counted and named
            record = {"row": unit["row"], "seed": unit["seed"], "physics_error": str(error)}
        return {**record, "cpu": time.process_time() - start}


def table_config(table, options: dict) -> dict:
    """What a table's records depend on: its ``CONFIG`` and the run's options, less the
    options that only pick units (a subset of rows), so a run on more rows reuses the records
    of a run on fewer."""
    return {"table": table.NAME, **getattr(table, "CONFIG", {}),
            **{k: v for k, v in options.items() if k not in UNIT_SELECTORS}}


def recorded_config(table, paths: list[Path], config: dict) -> dict:
    """The configuration to render ``paths``' records with: ``config``, unless they hold no
    record of it and were run with an earlier version of the table's task ids, the rest the
    same (records of ``TactoFind/Localize-v0`` are rendered as what they are, ``-v0``
    records). Records of any other configuration are refused by ``render_table``."""
    versionless = without_task_versions(plain(config))
    earlier = None
    for path in paths:
        store = RecordStore(path, table.NAME, config)
        if store.records:
            return config
        earlier = earlier or next((c for c in store.other_configs
                                   if without_task_versions(c) == versionless), None)
    return earlier if earlier is not None else config


def task_line(config: dict) -> list[str]:
    """The provenance line naming the task ids a table's records were run with."""
    ids = [config["env"]] if "env" in config else list(config.get("envs", ()))
    return [f"- task: {', '.join(f'`{i}`' for i in ids)}"] if ids else []


def split_line(config: dict) -> list[str]:
    """The provenance line naming the object split a table scored on and that split's role."""
    from tactofind_envs.objects.catalog import SPLIT_ROLES

    split = config.get("object_split")
    return [f"- objects: `{split}` split, which {SPLIT_ROLES[split]}"] if split else []


def _write_markdown(table, out: Path, records: list[dict], units: list[dict], seeds: str,
                    wall: float, workers: str, measured_at: str, rendered: bool = False,
                    config: dict | None = None) -> Path:
    lines = table.render(scored(records), units) + ["", *task_line(config or {}),
                                                    *split_line(config or {}),
                                                    world_line(records), *provenance(
        seeds, wall, workers, getattr(table, "EXTRA_PACKAGES", ())), *physics_error_lines(records)]
    lines = with_measured_at(lines, measured_at)
    path = out / f"{table.NAME}.md"
    if rendered and path.exists():  # records carry no machine: keep the one of their runs
        earlier = [line for line in path.read_text().splitlines()
                   if line.startswith("- machine:")]
        if earlier:
            lines = [earlier[0] if line.startswith("- machine:") else line for line in lines]
    return atomic_write(path, "\n".join(lines) + "\n")


def render_table(table, out: str | Path, sources: tuple = (), measured_at: str | None = None,
                 **options) -> Path:
    """Write ``out/NAME.md`` (and a complete ``NAME.json``) from every record already written
    for the table there and in ``sources`` (other output folders of runs of the same table),
    whatever their row and seed counts: for runs that were stopped, or split over processes."""
    out = Path(out)
    paths = [out / f"{table.NAME}.json"] + [Path(f) / f"{table.NAME}.json" for f in sources]
    config = recorded_config(table, paths, table_config(table, options))
    stores = [RecordStore(path, table.NAME, config) for path in paths]
    store = stores[0]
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
    return _write_markdown(table, out, records, [], seeds, wall,
                           "rendered from the records of earlier runs (wall time: their sum)",
                           measured_at or measured_at_summary(records), rendered=True,
                           config=store.config)


def run_table(table, scenes: int, seed_start: int, pool, out: str | Path, progress: bool = True,
              fresh: bool = False, budget_s: float | None = None, **options) -> dict:
    """Run (or resume) one table; returns ``{"markdown", "json", "records", "ran", "wall"}``.

    ``budget_s``: stop taking finished units after this many seconds (the records kept so
    far are written and rendered; a rerun resumes from them)."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    units = table.units(scenes, seed_start, **options)
    store = RecordStore(out / f"{table.NAME}.json", table.NAME, table_config(table, options),
                        fresh=fresh)
    keys = [unit_key(u) for u in units]
    world = world_fingerprint()
    # a record of another world (its code, models or objects changed since) is run again
    todo = [u for u, k in zip(units, keys, strict=True)
            if k not in store.records or store.records[k].get("world") != world]
    start = time.perf_counter()
    run_at = checked_out_commit()
    bar = tqdm(total=len(units), initial=len(units) - len(todo), desc=table.NAME, unit="scene",
               disable=not progress)
    finished = pool.imap_unordered(Timed(table.run_unit), todo)
    try:
        for i, record in finished:
            store.add(unit_key(todo[i]), {**record, "commit": run_at, "world": world})
            bar.update(1)
            if budget_s is not None and time.perf_counter() - start >= budget_s:
                break
    finally:
        finished.close()
        bar.close()
        store.save()
    wall = time.perf_counter() - start
    done = [k for k in keys if k in store.records]
    store.finish(done)
    records = [store.records[k] for k in done]
    seeds = f"{seed_start}..{seed_start + scenes - 1} per row"
    if len(done) < len(keys):
        seeds += f" ({len(done)} of {len(keys)} scenes: the time budget ran out)"
    resumed = len(units) - len(todo)
    workers = pool.describe() + (f"; {resumed} of {len(units)} scenes resumed from earlier "
                                 "records" if resumed else "")
    # Resumed records may come from an earlier commit.
    md = _write_markdown(table, out, records, units, seeds, wall, workers,
                         measured_at_summary(records) if resumed else "", config=store.config)
    return {"markdown": md, "json": store.path, "records": records, "ran": len(done) - resumed,
            "wall": wall}
