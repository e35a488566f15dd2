"""Dataset generation: radial-tapping rollouts of every object of a split at many random poses.

Jobs are (object, pose index) pairs mapped over worker processes: by default a local process
pool; ``generate(map_fn=...)`` takes any ``map_fn(fn, jobs)`` that yields ``(index, fn(job))``
in any order (the ``tactofind`` command passes ``tactofind.jobs``' process pool or Ray). Each
job's seed is a hash of
(base seed, object name, pose index), so a sequence does not depend on scheduling, on the number
of workers or on which objects were generated before; each object's poses go to one shard,
written atomically once all of its poses are done, and a rerun skips complete shards (resume)
and retries the rollouts of a shard that failed (empty, NaN displacement), keeping the others.

Distractors (``num_objects`` > 1) are drawn from the split by the rollout's seed
(``tap_among``); when they cannot be placed around the tapped object (``PlacementError``), the
same generator draws others, as a task's bin redraws its objects. Without redraws a large
tapped object failed with almost every draw: in 5-object bins 20 % of the train rollouts and 47 %
of the val ones failed, most of them the largest objects'.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .dataset import (
    TouchSequence,
    read_shard,
    shard_complete,
    shard_name,
    write_manifest,
    write_shard,
)

DEFAULT_TAPPING = {"friction": 0.5, "static_objects": False, "sensor_noise": 0.0,
                   "relocalize": True, "num_objects": 1}
# num_objects > 1: the tapped object shares the bin with num_objects - 1 distractors drawn
# from the same split by the rollout's seed (``tap_among``), as in Identify-v1's bins.
DISTRACTOR_DRAWS = 20  # draws of other distractors when the drawn ones do not fit around it

# Per-process state of the default pool, set by _init_worker (fork inherits injected callables).
_STATE: dict = {}


def job_seed(base_seed: int, object_name: str, pose: int) -> int:
    """Seed of one rollout: a stable hash of (base seed, object, pose), in [0, 2**31)."""
    digest = hashlib.sha256(f"{int(base_seed)}|{object_name}|{int(pose)}".encode()).digest()
    return int.from_bytes(digest[:8], "little") % (2**31)


def _default_tap_fn():
    try:
        from tactofind_policies.tapping import tap_object
    except ImportError as exc:
        raise RuntimeError(
            "tactofind_policies.tapping (the radial-tapping policy) is not available; "
            "dataset generation needs it"
        ) from exc
    return tap_object


def _default_objects(split: str, object_set: str | None = None) -> list:
    from tactofind_envs.objects import load_object_set

    if object_set is None:
        return list(load_object_set(split=split))
    return list(load_object_set(split=split, object_set=str(object_set)))


def _init_worker(objects, tap_fn, tapping: dict) -> None:
    """Index the assets and resolve the tapping function once per process."""
    _STATE["assets"] = {a.name: a for a in objects}
    _STATE["tap_fn"] = tap_fn
    _STATE["tapping"] = dict(tapping)


class Rollout:
    """One job as a picklable callable: ``Rollout(objects, tap_fn, tapping)((name, pose, seed))``
    taps one object at one pose; a failed rollout becomes an empty sequence plus its error."""

    def __init__(self, objects, tap_fn, tapping: dict):
        self.assets = {a.name: a for a in objects}
        self.tap_fn, self.tapping = tap_fn, dict(tapping)

    def __call__(self, job: tuple[str, int, int]) -> tuple[TouchSequence, str | None]:
        return _tap(self.assets, self.tap_fn, self.tapping, job)


def _run_job(job: tuple[str, int, int]) -> tuple[TouchSequence, str | None]:
    return _tap(_STATE["assets"], _STATE["tap_fn"], _STATE["tapping"], job)


def distractors_for(assets: dict, name: str, count: int) -> list:
    """The split's other assets, in name order, that ``count`` distractors are drawn from."""
    others = sorted(n for n in assets if n != name)
    if count > len(others):
        raise ValueError(f"num_objects={count + 1} needs {count} distractors; the split has "
                         f"{len(others)} other objects")
    return [assets[n] for n in others]


def tap_among(tap_fn, asset, seed: int, others: list, count: int, options: dict):
    """``tap_fn`` of ``asset`` among ``count`` distractors drawn from ``others`` without
    replacement by ``seed``; when they cannot be placed clear of each other
    (``PlacementError``), the same generator's next draw, up to ``DISTRACTOR_DRAWS``."""
    from tactofind_envs.world.scene import PlacementError

    rng = np.random.default_rng(seed)
    for draw in range(DISTRACTOR_DRAWS):
        picks = rng.choice(len(others), count, replace=False)
        try:
            return tap_fn(asset, seed=seed, distractors=tuple(others[i] for i in picks),
                          **options)
        except PlacementError:
            if not count or draw == DISTRACTOR_DRAWS - 1:
                raise


def failed(sequence: TouchSequence) -> bool:
    """Did this rollout fail (an error, recorded as an empty sequence with NaN displacement)?"""
    return len(sequence.points) == 0 and not np.isfinite(sequence.displacement)


def _tap(assets: dict, tap_fn, tapping: dict, job) -> tuple[TouchSequence, str | None]:
    name, pose, seed = job
    tapping = dict(tapping)
    num_objects = int(tapping.pop("num_objects", 1))
    try:
        if num_objects > 1:
            others = distractors_for(assets, name, num_objects - 1)
            rec = tap_among(tap_fn, assets[name], seed, others, num_objects - 1, tapping)
        else:
            rec = tap_fn(assets[name], seed=seed, **tapping)
        seq = TouchSequence(
            np.asarray(rec.points, np.float32).reshape(-1, 3),
            np.asarray(rec.finger, np.int64).reshape(-1),
            np.asarray(rec.tap, np.int64).reshape(-1),
            name, pose, seed, float(rec.displacement),
        )
        return seq, None
    except Exception as exc:  # keep the run going; the shard records an empty rollout
        empty = TouchSequence(np.zeros((0, 3), np.float32), np.zeros(0, np.int64),
                              np.zeros(0, np.int64), name, pose, seed, float("nan"))
        return empty, f"{name} pose {pose} (seed {seed}): {type(exc).__name__}: {exc}"


def generate(
    out: str | Path,
    split: str = "train",
    poses: int = 20,
    jobs: int = 2,
    seed: int = 0,
    tapping: dict | None = None,
    objects: list | None = None,
    tap_fn=None,
    progress: bool = True,
    object_set: str | Path | None = None,
    map_fn=None,
    workers: int | None = None,
) -> dict:
    """Generate (or resume) ``out/split``; returns a summary dict (also saved as the manifest).

    ``objects`` (assets with ``name``/``family``) and ``tap_fn`` (``tap_object``'s signature)
    default to the project's object set (or the user's folder ``object_set``) and tapping
    policy; tests inject synthetic ones. ``map_fn(fn, jobs)`` (yielding ``(index, result)``)
    replaces the default pool of ``jobs`` processes; ``workers`` is then the worker count it
    really uses, for the manifest.
    """
    if poses < 1:
        raise ValueError(f"poses must be >= 1, got {poses}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    tapping = {**DEFAULT_TAPPING, **(tapping or {})}
    if not isinstance(tapping["num_objects"], int) or tapping["num_objects"] < 1:
        raise ValueError(f"num_objects must be an integer >= 1, got {tapping['num_objects']!r}")
    split_dir = Path(out) / split
    split_dir.mkdir(parents=True, exist_ok=True)
    for stale in [*split_dir.glob(".tmp-*"), *split_dir.glob(".*.tmp*")]:  # left by a kill
        stale.unlink()
    tap_fn = tap_fn if tap_fn is not None else _default_tap_fn()  # fail before any work
    assets = objects if objects is not None else _default_objects(split, object_set)
    if not assets:
        raise ValueError(f"object split {split!r} has no objects")
    family = {a.name: str(getattr(a, "family", "")) for a in assets}
    buffers: dict[str, list[TouchSequence]] = {}  # per object to (re)write: sequences kept
    expected: dict[str, int] = {}  # sequences its shard will hold (a kept shard may hold more)
    work = []
    for a in assets:
        path = split_dir / shard_name(a.name)
        kept = read_shard(path) if shard_complete(path, poses) else None
        redo = range(poses) if kept is None else [s.pose for s in kept if failed(s)]
        if redo:
            buffers[a.name] = [s for s in kept or [] if not failed(s)]
            expected[a.name] = poses if kept is None else len(kept)
            work += [(a.name, p, job_seed(seed, a.name, p)) for p in redo]
    todo = list(buffers)
    start = time.perf_counter()
    errors: list[str] = []
    init = (assets, tap_fn, tapping)
    bar = tqdm(total=len(work), desc=f"tapping {split}", unit="roll", disable=not progress)

    def collect(result):
        seq, err = result
        if err:
            errors.append(err)
        buf = buffers[seq.object_name]
        buf.append(seq)
        if len(buf) == expected[seq.object_name]:
            buf.sort(key=lambda s: s.pose)
            write_shard(split_dir / shard_name(seq.object_name), buf, family[seq.object_name])
            buffers[seq.object_name] = []
        bar.update(1)

    if map_fn is not None:
        rollout = Rollout(*init)
        for _, result in map_fn(rollout, work):
            collect(result)
    elif jobs == 1 or len(work) <= 1:
        _init_worker(*init)
        for job in work:
            collect(_run_job(job))
    else:
        ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
        with ctx.Pool(jobs, initializer=_init_worker, initargs=init) as pool:
            for result in pool.imap_unordered(_run_job, work, chunksize=1):
                collect(result)
    bar.close()
    elapsed = time.perf_counter() - start
    previous = split_dir / "manifest.json"
    total = elapsed
    used = int(workers) if (map_fn is not None and workers) else jobs
    if previous.is_file() and len(work) < len(assets) * poses:  # a resumed run: add up
        total += float(json.loads(previous.read_text()).get("total_seconds", 0.0))
    summary = {
        "split": split, "poses": poses, "seed": seed, "jobs": used, "tapping": tapping,
        "objects": len(assets), "generated_objects": len(todo), "rollouts": len(work),
        "failed_rollouts": len(errors), "errors": errors[:50],
        "seconds": round(elapsed, 2), "total_seconds": round(total, 2),
        "seconds_per_rollout": round(elapsed * used / max(1, len(work)), 3),
    }
    write_manifest(split_dir, summary)
    return summary
