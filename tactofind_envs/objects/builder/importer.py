"""Import a folder of user meshes: isolated workers, a fallback chain, a time limit per mesh.

:func:`import_folder` finds the objects of a folder (:func:`tactofind_envs.objects.builder.folder.scan`),
reuses finished cache entries and imports the rest, ``jobs`` at a time. Each object is a small
state machine whose every step runs in a fresh worker process
(:mod:`tactofind_envs.objects.builder.isolate`): ``prepare`` (read, repair, scale), then the methods of
:data:`tactofind_envs.objects.builder.stages.METHODS` until one passes the physical checks. A crash, a
timeout or an error of a step is recorded in the object's ``attempts`` and the next method
runs; the caller's process never ends because of a mesh.

Time limit (``timeout``, default 120 s) is per mesh and covers all its steps, so the worst mesh
costs at most that. The last method (one convex hull, seconds at most) keeps a reserve of
:func:`hull_reserve` seconds; each coacd-based method may use an equal share of what is left
before the reserve by :data:`WEIGHTS` (35 %, 45 %, 20 % when each uses all of its share; a
method that ends early leaves its time to the next), so a hanging first method still leaves
time for the next. Each worker runs coacd on ``cores // jobs`` OpenMP threads (unless
OMP_NUM_THREADS is set). An entry whose chain lost a step to the limit is rebuilt when a later
import allows more time.

``map_fn`` (``tactofind objects import --backend ray``: Ray tasks) runs one unit per mesh
instead, :func:`import_unit`: it runs the same chain in the same isolated workers (a crash in coacd
is still an attempt, not a lost task) but builds in a private folder and returns the entry and its
files; this process publishes them, so only it writes the cache. The records are the same as
those of the local workers.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import time
from collections import deque
from pathlib import Path

from tactofind_envs.extras import import_extra
from tactofind_envs.objects.asset import ObjectAsset
from tactofind_envs.objects.builder.folder import scan
from tactofind_envs.objects.builder.isolate import Call, wait_any, warm_up
from tactofind_envs.objects.builder.stages import DEFAULT_DECOMPOSER, FIRST_CHOICE, METHODS, resolve
from tactofind_envs.objects.cache import CACHE_VERSION, ENTRY, Cache, object_key

tqdm = import_extra("tqdm", "objects").tqdm

DEFAULT_TIMEOUT = 120.0
MIN_STEP = 0.5  # s: a step with less time than this left is skipped
# Shares of the time before the hull's reserve; a method that ends early leaves its time to
# the next ones (each gets its weight over the weights still to come of what is left).
WEIGHTS = {"coacd": 0.35, "coacd-preprocess": 0.45, "voxel-coacd": 0.2}


def hull_reserve(timeout: float) -> float:
    """Seconds kept for the last method (a convex hull and its physical checks)."""
    return min(max(0.15 * timeout, 2.0), 20.0)


def default_jobs() -> int:
    """All cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


@dataclasses.dataclass
class ObjectReport:
    """What happened to one object: the row of the summary table and its record."""

    name: str
    files: list[str]
    key: str = ""
    status: str = "pending"  # imported | cached | refused | failed
    method: str = ""
    faces: int = 0
    parts: int = 0
    seconds: float = 0.0
    warnings: list[str] = dataclasses.field(default_factory=list)
    attempts: list[dict] = dataclasses.field(default_factory=list)
    reason: str = ""

    @property
    def usable(self) -> bool:
        return self.status in ("imported", "cached")

    @property
    def fallback(self) -> bool:
        return self.usable and self.method not in FIRST_CHOICE


@dataclasses.dataclass
class ImportResult:
    """Reports (folder order), the assets of usable objects, and the run's settings."""

    folder: str
    reports: list[ObjectReport]
    assets: list[ObjectAsset]
    jobs: int
    timeout: float
    seconds: float

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.reports:
            label = r.method if r.usable else r.status
            out[label] = out.get(label, 0) + 1
        return out


class _Job:
    """One object's steps: prepare, then the methods in order, within one deadline."""

    def __init__(self, report: ObjectReport, files: list[Path], rescale, timeout, decomposer,
                 cache: Cache):
        self.report, self.files, self.rescale = report, files, rescale
        self.timeout, self.decomposer, self.cache = float(timeout), decomposer, cache
        self.lock = None
        self.build: Path | None = None
        self.steps = deque(["prepare", *METHODS])
        self.deadline = None
        self.started = 0.0
        self.prepared: dict = {}
        self.result: dict | None = None
        self.timed_out = False
        self.threads: int | None = None

    def next_call(self) -> Call | None:
        """The worker call of the next step, or None when the job has finished."""
        if self.deadline is None:
            warm_up()
            self.started = time.monotonic()
            self.deadline = self.started + self.timeout
            self.build = self.cache.new_build_dir(self.report.key)
        reserve = hull_reserve(self.timeout)
        while self.steps and self.report.status == "pending":
            step = self.steps[0]
            left = self.deadline - time.monotonic()
            if step == "hull":
                limit = max(left, MIN_STEP)
            else:
                weights = sum(WEIGHTS.get(s, 0.0) for s in self.steps)
                share = 1.0 if step == "prepare" else WEIGHTS[step] / weights
                limit = (left - reserve) * share
            if limit < MIN_STEP:
                self.steps.popleft()
                self.report.attempts.append({"method": step, "outcome": "skipped",
                                             "seconds": 0.0, "detail": "no time left"})
                if step == "prepare":
                    self._end("failed", "no time left to read the mesh")
                continue
            if step == "prepare":
                args = ([str(f) for f in self.files], self.rescale, str(self.build))
                return Call("tactofind_envs.objects.builder.stages:prepare", args, limit, tag=self,
                            threads=self.threads)
            args = (str(self.build), step, self.seed, self.decomposer,
                    bool(self.prepared.get("convex")))
            return Call("tactofind_envs.objects.builder.stages:decompose", args, limit, tag=self,
                        threads=self.threads)
        return None

    @property
    def seed(self) -> int:
        return int(self.report.key[:8], 16)

    def record(self, outcome) -> None:
        step = self.steps.popleft()
        self.report.attempts.append({"method": step, "outcome": outcome.status,
                                     "seconds": outcome.seconds, "detail": outcome.detail})
        self.timed_out |= outcome.status == "timeout"
        if step == "prepare":
            if outcome.status == "ok":
                self.prepared = outcome.value
                self.report.faces = int(outcome.value["faces"])
                self.report.warnings.extend(outcome.value["warnings"])
            elif outcome.status == "refused":
                self._end("refused", outcome.detail)
            else:
                self._end("failed", f"reading and repair {outcome.status}: {outcome.detail}")
            return
        if outcome.status == "ok":
            self.result = outcome.value
            self.report.method = outcome.value["method"]
            self.report.parts = int(outcome.value["num_parts"])
            if step != METHODS[0]:
                self.report.warnings.append(f"fell back to {step}")
            self._end("imported")
        elif not self.steps:  # the last method failed too
            if outcome.status == "refused":
                self._end("refused", outcome.detail)
            else:
                self._end("failed", f"every method failed (last: {outcome.status}: "
                                    f"{outcome.detail})")

    def _end(self, status: str, reason: str = "") -> None:
        self.report.status, self.report.reason = status, reason
        self.steps.clear()

    def finish(self) -> None:
        """Publish the entry (imported or refused) and release the lock."""
        r = self.report
        r.seconds = round(time.monotonic() - self.started, 3) if self.deadline else 0.0
        try:
            record = {"method": r.method, "faces": r.faces, "warnings": r.warnings,
                      "attempts": r.attempts, "seconds": r.seconds, "timeout_s": self.timeout,
                      "timed_out": self.timed_out, "cache_version": CACHE_VERSION}
            if r.status == "imported":
                stage = self.build / self.result["method"].replace("convex", "coacd")
                for name in ("visual.obj", "collision.obj"):
                    os.replace(stage / name, self.build / name)
                self._tidy()
                entry = dict(self.result, seed=self.seed, source=str(self.files[0]),
                             **{"import": record})
                self.cache.publish(r.key, self.build, entry)
            elif r.status == "refused":
                self._tidy()
                self.cache.publish(r.key, self.build, {"refused": r.reason, "import": record,
                                                       "source": str(self.files[0])})
            elif self.build is not None:
                shutil.rmtree(self.build, ignore_errors=True)
        finally:
            if self.lock is not None:
                self.lock.release()
                self.lock = None

    def _tidy(self) -> None:
        for path in self.build.iterdir():
            if path.is_dir():
                shutil.rmtree(path)
            elif path.name not in ("visual.obj", "collision.obj"):
                path.unlink()


def _from_entry(report: ObjectReport, entry: dict) -> None:
    record = entry.get("import", {})
    report.status = "refused" if "refused" in entry else "cached"
    report.reason = entry.get("refused", "")
    report.method = record.get("method", "")
    report.faces = int(record.get("faces", 0))
    report.parts = int(entry.get("num_parts", 0))
    report.warnings = list(record.get("warnings", []))
    report.attempts = list(record.get("attempts", []))


def _reusable(entry: dict | None, timeout: float) -> bool:
    if entry is None:
        return False
    record = entry.get("import", {})
    return not (record.get("timed_out") and timeout > float(record.get("timeout_s", 0)) + 1e-9)


def import_folder(folder, rescale: float | None = None, jobs: int | None = None,
                  timeout: float = DEFAULT_TIMEOUT, decomposer: str = DEFAULT_DECOMPOSER,
                  progress: bool = True, cache: Cache | None = None,
                  map_fn=None) -> ImportResult:
    """Import every object of ``folder`` into the cache (see module docstring).

    ``map_fn(fn, units)``, yielding ``(index, fn(units[index]))`` in any order (a Ray pool's
    ``imap_unordered``), runs one :func:`import_unit` per mesh instead of the ``jobs`` local
    workers; ``jobs`` is then only the worker count the report names."""
    if rescale is not None and not 0.005 <= float(rescale) <= 1.0:
        raise ValueError(f"rescale={rescale!r}: give the target size in metres (0.005-1.0)")
    if not float(timeout) > 0:
        raise ValueError(f"timeout={timeout!r}: give the per-mesh time limit in seconds (> 0)")
    jobs = default_jobs() if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs={jobs!r}: give the number of worker processes (>= 1)")
    try:
        resolve(decomposer)  # fail here, not in every worker
    except (ValueError, ImportError, AttributeError) as err:
        raise ValueError(f"decomposer={decomposer!r} cannot be imported as 'module:function' "
                         f"({type(err).__name__}: {err})") from err
    cache = cache or Cache()
    threads = None if "OMP_NUM_THREADS" in os.environ else max(1, default_jobs() // jobs)
    start = time.monotonic()
    objects, refused = scan(Path(folder))
    reports = [ObjectReport(name, [str(f) for f in files]) for name, files in objects]
    for report, (_, files) in zip(reports, objects, strict=True):
        report.key = object_key(files, rescale)
    bar = tqdm(total=len(reports), desc="importing meshes", unit="mesh", disable=not progress)

    def done(report: ObjectReport) -> None:
        bar.update()
        bar.set_postfix_str(f"{report.name}: {report.method or report.status}")

    try:
        if map_fn is None:
            _run_local(reports, rescale, timeout, decomposer, cache, jobs, threads, done)
        else:
            _run_units(reports, rescale, timeout, decomposer, cache, map_fn, done)
    finally:
        bar.close()
    assets = []
    for report in reports:
        if report.usable:
            entry = cache.entry(report.key)
            entry.update({"name": report.name, "family": "user", "split": "user"})
            assets.append(ObjectAsset.from_entry(entry, cache.path(report.key)))
    reports += [ObjectReport(name, [str(path)], status="refused", reason=reason)
                for name, path, reason in refused]
    return ImportResult(str(folder), reports, assets, jobs, float(timeout),
                        round(time.monotonic() - start, 3))


def _run_local(reports, rescale, timeout, decomposer, cache: Cache, jobs: int, threads,
               done) -> None:
    """``jobs`` objects at a time from this process, each step in a fresh isolated worker."""
    pending = deque(_Job(r, [Path(f) for f in r.files], rescale, timeout, decomposer, cache)
                    for r in reports)
    waiting: list[_Job] = []  # locked by another process
    ready: deque[_Job] = deque()
    running: list[Call] = []
    claimed: list[_Job] = []
    try:
        while pending or waiting or ready or running:
            for job in list(waiting) + list(pending):  # claim what can be claimed
                entry = cache.entry(job.report.key)
                if _reusable(entry, timeout):
                    _from_entry(job.report, entry)
                    (waiting if job in waiting else pending).remove(job)
                    done(job.report)
                    continue
                if job in pending and len(ready) + len(running) >= jobs:
                    continue
                lock = cache.lock(job.report.key)
                (waiting if job in waiting else pending).remove(job)
                if lock is None:
                    waiting.append(job)
                    continue
                entry = cache.entry(job.report.key)  # finished while we took the lock?
                if _reusable(entry, timeout):
                    lock.release()
                    _from_entry(job.report, entry)
                    done(job.report)
                    continue
                job.lock = lock
                job.threads = threads
                claimed.append(job)
                ready.append(job)
            while ready and len(running) < jobs:
                job = ready.popleft()
                call = job.next_call()
                if call is None:
                    job.finish()
                    done(job.report)
                else:
                    running.append(call)
            if not running:
                if waiting and not ready:
                    time.sleep(0.25)
                continue
            for call in wait_any(running, timeout=0.25 if waiting else 5.0):
                running.remove(call)
                call.tag.record(call.outcome)
                ready.appendleft(call.tag)
    finally:
        for call in running:  # an interrupt (Ctrl-C): stop the workers
            call.kill()
        for job in claimed:  # no-ops for finished jobs; drops unfinished builds and locks
            if job.report.status == "pending":
                job.finish()


def _run_units(reports, rescale, timeout, decomposer, cache: Cache, map_fn, done) -> None:
    """One :func:`import_unit` per object not in the cache, through ``map_fn``; publish each."""
    todo = []
    for i, report in enumerate(reports):
        entry = cache.entry(report.key)
        if _reusable(entry, timeout):
            _from_entry(report, entry)
            done(report)
        else:
            todo.append(i)
    units = [(reports[i], rescale, timeout, decomposer) for i in todo]
    for n, (report, entry, files) in map_fn(import_unit, units):
        reports[todo[n]] = report
        _publish(cache, report, entry, files, timeout)
        done(report)


def import_unit(unit: tuple) -> tuple[ObjectReport, dict | None, dict[str, bytes]]:
    """Import one object (``(report, rescale, timeout, decomposer)``) into a private folder:
    (its report, the entry to publish or None when it failed, the entry's files by name).

    A unit of work for any worker (a Ray task): it writes no shared path, and every step still
    runs in an isolated worker with its time limit. It reads the mesh files at their paths, so a
    Ray node must see the mesh folder where the caller does."""
    report, rescale, timeout, decomposer = unit
    files = [Path(f) for f in report.files]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise FileNotFoundError(f"{missing[0]} is not on this machine: a Ray node must see the "
                                f"mesh folder at the path the importing machine gives")
    # One CPU per unit: coacd on one OpenMP thread unless the user set OMP_NUM_THREADS.
    threads = None if "OMP_NUM_THREADS" in os.environ else 1
    with tempfile.TemporaryDirectory(prefix="tactofind-import-") as tmp:
        cache = Cache(Path(tmp))
        job = _Job(report, files, rescale, timeout, decomposer, cache)
        job.lock, job.threads = cache.lock(report.key), threads  # a private cache: always free
        try:
            while (call := job.next_call()) is not None:
                while call.poll() is None:
                    wait_any([call], timeout=5.0)
                job.record(call.outcome)
        finally:
            job.finish()
        entry = cache.entry(report.key)
        blobs = {} if entry is None else {p.name: p.read_bytes()
                                          for p in cache.path(report.key).iterdir()
                                          if p.name != ENTRY}
    return report, entry, blobs


def _publish(cache: Cache, report: ObjectReport, entry: dict | None, files: dict[str, bytes],
             timeout: float) -> None:
    """Write a unit's entry into the cache under its lock (an entry another importer published
    meanwhile wins, as in the local workers); a failed unit leaves nothing."""
    if entry is None:
        return
    while (lock := cache.lock(report.key)) is None:  # another process is building it
        time.sleep(0.25)
    try:
        existing = cache.entry(report.key)
        if _reusable(existing, timeout):
            _from_entry(report, existing)
            return
        build = cache.new_build_dir(report.key)
        for name, data in files.items():
            (build / name).write_bytes(data)
        cache.publish(report.key, build, entry)
    finally:
        lock.release()


__all__ = ["import_folder", "import_unit", "ImportResult", "ObjectReport", "DEFAULT_TIMEOUT", "hull_reserve"]
