"""Synthetic radial tapping on simple shapes, for the encoder tests (no simulator needed).

Each fake object is a tapered superellipse prism; a fake rollout places it at a random yaw and
xy offset and "taps" it with three fingers moving radially at fixed hand azimuths, one tap per
height, with millimetre noise -- the shape of ``tap_object``'s output, not its physics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactofind_policies.encoder.dataset import TouchDataset, TouchSequence


@dataclass
class FakeAsset:
    """Stands in for ``ObjectAsset``: name, split, family plus the shape's parameters."""

    name: str
    a: float
    b: float
    height: float
    taper: float
    power: float
    split: str = "train"
    family: str = "synthetic"


@dataclass
class FakeRecord:
    """Stands in for ``TapRecord``."""

    points: np.ndarray
    finger: np.ndarray
    tap: np.ndarray
    object_name: str
    displacement: float


def make_assets(n: int, seed: int = 0) -> list[FakeAsset]:
    """``n`` distinct random shapes."""
    rng = np.random.default_rng(seed)
    return [FakeAsset(f"shape_{i:03d}", rng.uniform(0.03, 0.07), rng.uniform(0.015, 0.05),
                      rng.uniform(0.05, 0.2), rng.uniform(-0.6, 0.6),
                      float(rng.choice([2.0, 4.0, 1.2])))
            for i in range(n)]


def radius(asset: FakeAsset, phi: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Surface radius of the shape in body direction ``phi`` at height ``z``."""
    p = asset.power
    r = (np.abs(np.cos(phi) / asset.a) ** p + np.abs(np.sin(phi) / asset.b) ** p) ** (-1 / p)
    return r * (1.0 - asset.taper * z / asset.height * 0.5)


def fake_tap(asset: FakeAsset, seed: int, friction=0.5, static_objects=False,
             sensor_noise=0.0, relocalize=True) -> FakeRecord:
    """A deterministic fake rollout of ``tap_object``'s signature."""
    rng = np.random.default_rng(seed)
    yaw, centre = rng.uniform(0, 2 * np.pi), rng.uniform(-0.1, 0.1, size=2)
    hand = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    heights = np.arange(0.01, asset.height, 0.008)
    pts, fin, tap = [], [], []
    for k, z in enumerate(heights):
        for j, alpha in enumerate(hand):
            if rng.random() < 0.1:  # a missed tap
                continue
            r = radius(asset, np.array(alpha - yaw), np.array(z))
            xy = centre + r * np.array([np.cos(alpha), np.sin(alpha)])
            pts.append([*(xy + rng.normal(0, 0.001, 2)), z])
            fin.append(j)
            tap.append(k)
    return FakeRecord(np.asarray(pts, np.float32).reshape(-1, 3), np.asarray(fin, np.int64),
                      np.asarray(tap, np.int64), asset.name, 0.0)


def make_dataset(n_objects: int, poses: int, seed: int = 0) -> TouchDataset:
    """A synthetic ``TouchDataset``."""
    seqs = []
    for asset in make_assets(n_objects, seed):
        for p in range(poses):
            s = seed * 100003 + int(asset.name.split("_")[1]) * 131 + p
            rec = fake_tap(asset, s)
            seqs.append(TouchSequence(rec.points, rec.finger, rec.tap, asset.name, p, s))
    return TouchDataset.from_sequences(seqs)
