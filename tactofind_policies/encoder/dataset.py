"""Tapping-sequence shards on disk: one ``.npz`` per object, written atomically, read as a dataset.

Layout: ``DIR/<split>/<object>.npz`` (all poses of one object, concatenated with offsets) and
``DIR/<split>/manifest.json`` (how the split was generated). A shard is written to a temporary
name in the same folder and renamed into place, so a shard that exists is complete; generation
resumes by skipping objects whose shard already reads back with the expected number of poses.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactofind_envs.atomic import atomic_path, atomic_write

SHARD_VERSION = 1


@dataclass
class TouchSequence:
    """One radial-tapping rollout: contacts in tap order plus where it came from."""

    points: np.ndarray  # (T, 3) float32, world metres
    finger: np.ndarray  # (T,) int64 in {0, 1, 2}
    tap: np.ndarray  # (T,) int64, 0 = lowest height
    object_name: str
    pose: int = 0
    seed: int = 0
    displacement: float = 0.0
    source: int = 0  # which pooled dataset root it came from (not stored in shards)

    def as_tuple(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points, finger, tap), the encoder's input."""
        return self.points, self.finger, self.tap


def shard_name(object_name: str) -> str:
    """File name of an object's shard (names made filesystem-safe)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", object_name) + ".npz"


def write_shard(path: str | Path, sequences: list[TouchSequence], family: str = "") -> Path:
    """Write one object's sequences to ``path`` atomically (temp file, then rename)."""
    path = Path(path)
    if not sequences:
        raise ValueError(f"write_shard({path}): no sequences to write")
    names = {s.object_name for s in sequences}
    if len(names) != 1:
        raise ValueError(f"write_shard({path}): one object per shard, got {sorted(names)}")
    lengths = [len(s.points) for s in sequences]
    arrays = {
        "version": np.array(SHARD_VERSION),
        "object_name": np.array(sequences[0].object_name),
        "family": np.array(family),
        "offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        "points": np.concatenate([np.asarray(s.points, np.float32).reshape(-1, 3)
                                  for s in sequences]),
        "finger": np.concatenate([np.asarray(s.finger, np.int64).reshape(-1) for s in sequences]),
        "tap": np.concatenate([np.asarray(s.tap, np.int64).reshape(-1) for s in sequences]),
        "pose": np.array([s.pose for s in sequences], np.int64),
        "seed": np.array([s.seed for s in sequences], np.int64),
        "displacement": np.array([s.displacement for s in sequences], np.float64),
    }
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def read_shard(path: str | Path) -> list[TouchSequence]:
    """Sequences of one shard; ValueError naming the file if it is unreadable."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            if int(data["version"]) != SHARD_VERSION:
                raise ValueError(f"shard version {int(data['version'])} != {SHARD_VERSION}")
            name = str(data["object_name"])
            off, pts, fin, tap = data["offsets"], data["points"], data["finger"], data["tap"]
            pose, seed, disp = data["pose"], data["seed"], data["displacement"]
    except Exception as exc:  # zip, key or version errors: the file is not a usable shard
        raise ValueError(f"unreadable touch shard {path}: {exc}") from exc
    return [
        TouchSequence(pts[a:b], fin[a:b], tap[a:b], name, int(pose[i]), int(seed[i]),
                      float(disp[i]))
        for i, (a, b) in enumerate(zip(off[:-1], off[1:], strict=True))
    ]


def shard_complete(path: str | Path, poses: int) -> bool:
    """True when ``path`` reads back as a shard with at least ``poses`` sequences."""
    try:
        return Path(path).is_file() and len(read_shard(path)) >= poses
    except ValueError:
        return False


def write_manifest(split_dir: str | Path, info: dict) -> None:
    """Record how a split was generated (atomically)."""
    atomic_write(Path(split_dir) / "manifest.json", json.dumps(info, indent=2, sort_keys=True))


@dataclass
class TouchDataset:
    """Sequences grouped by object name (only objects with at least one sequence)."""

    by_object: dict[str, list[TouchSequence]] = field(default_factory=dict)
    manifest: dict = field(default_factory=dict)

    @property
    def objects(self) -> list[str]:
        """Object names, sorted."""
        return sorted(self.by_object)

    def __len__(self) -> int:
        return sum(len(v) for v in self.by_object.values())

    def filtered(self, min_points: int = 1, min_poses: int = 1) -> TouchDataset:
        """Drop sequences with fewer than ``min_points`` contacts, then sparse objects."""
        kept = {}
        for name, seqs in self.by_object.items():
            good = [s for s in seqs if len(s.points) >= min_points]
            if len(good) >= min_poses:
                kept[name] = good
        return TouchDataset(kept, dict(self.manifest))

    @classmethod
    def from_sequences(cls, sequences: list[TouchSequence]) -> TouchDataset:
        """Group a flat list of sequences by object."""
        by: dict[str, list[TouchSequence]] = {}
        for s in sequences:
            by.setdefault(s.object_name, []).append(s)
        return cls(by)


def load_split(root: str | Path, split: str | None = None) -> TouchDataset:
    """Read every shard of ``root/split`` (or of ``root`` itself when split is None)."""
    folder = Path(root) / split if split else Path(root)
    if not folder.is_dir():
        raise FileNotFoundError(
            f"no touch dataset at {folder}; generate one with "
            f"`tactofind encoder data --out {root} --split {split or 'train'}`"
        )
    shards = sorted(p for p in folder.glob("*.npz") if not p.name.startswith("."))
    if not shards:
        raise FileNotFoundError(f"no shards (*.npz) in {folder}")
    dataset = TouchDataset.from_sequences([s for p in shards for s in read_shard(p)])
    manifest = folder / "manifest.json"
    if manifest.is_file():
        dataset.manifest = json.loads(manifest.read_text())
    return dataset


def save_sample(dataset: TouchDataset, path: str | Path, objects: int = 12, poses: int = 3,
                min_points: int = 3) -> Path:
    """A small JSON excerpt of a dataset (first objects/poses, 0.1 mm rounding), for tests.

    The shipped weights come with such an excerpt of the val split, so a test can check that
    they beat chance without the simulator.
    """
    data = dataset.filtered(min_points=min_points, min_poses=poses)
    rows = [{"object": s.object_name, "pose": s.pose,
             "points": np.round(np.asarray(s.points, float), 4).tolist(),
             "finger": np.asarray(s.finger).tolist(), "tap": np.asarray(s.tap).tolist()}
            for name in data.objects[:objects] for s in data.by_object[name][:poses]]
    return atomic_write(path, json.dumps({"version": SHARD_VERSION, "sequences": rows}))


def load_sample(path: str | Path) -> TouchDataset:
    """Read an excerpt written by ``save_sample``."""
    rows = json.loads(Path(path).read_text())["sequences"]
    return TouchDataset.from_sequences([
        TouchSequence(np.asarray(r["points"], np.float32).reshape(-1, 3),
                      np.asarray(r["finger"], np.int64), np.asarray(r["tap"], np.int64),
                      r["object"], int(r["pose"])) for r in rows])
