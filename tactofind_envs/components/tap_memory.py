"""Tap memory (Identify-v1's): contact points per candidate, the target's, and the tap rule.

Points live in a fixed slot per (level, finger), so a buffer of MAX_LEVELS * 3 points says by
its layout which tap and which finger produced each point. After a tap that touched, the center
estimate may follow the contacts by exponential smoothing (relocalization):
c_new = gamma * c_old + (1 - gamma) * mean(contact points).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from gymnasium import spaces

from tactofind_envs import constants as C
from tactofind_envs.world.tapping import GAMMA, MAX_LEVELS, TAP_BASE, TAP_STEP

SLOTS = MAX_LEVELS * 3
MAX_TAP_COUNT = 1000.0  # observation bound of taps per (candidate, level); episodes end sooner


@dataclass
class TapBuffer:
    """Contact points of one object, a slot per (level, finger); plus the center estimate."""

    center: np.ndarray  # (2,) current center estimate (x, y), m
    points: np.ndarray = field(default_factory=lambda: np.zeros((SLOTS, 3)))
    mask: np.ndarray = field(default_factory=lambda: np.zeros(SLOTS, bool))
    taps: int = 0
    level_taps: np.ndarray = field(default_factory=lambda: np.zeros(MAX_LEVELS))  # taps per level
    successful_taps: int = 0  # contacts recorded (one per finger that touched)
    last_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def record(self, level: int, contact: np.ndarray, tips: np.ndarray) -> None:
        self.taps += 1
        self.level_taps[level] += 1
        slots = level * 3 + np.flatnonzero(contact)
        self.points[slots] = tips[contact]
        self.mask[slots] = True
        self.successful_taps += int(contact.sum())
        self.last_points = tips[contact].copy()

    def relocalize(self, gamma: float = GAMMA) -> None:
        if len(self.last_points):
            self.center = gamma * self.center + (1 - gamma) * self.last_points[:, :2].mean(0)

    def sequence(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points (T, 3), finger (T,), tap level (T,)) in tap order, for the encoder."""
        slots = np.flatnonzero(self.mask)
        return self.points[slots].astype(np.float32), slots % 3, slots // 3


@dataclass
class TapProgress:
    """The paper's level-by-level rule: tap up from level 0 until a tap touches nothing above
    an earlier contact (the top was passed), or nothing in the first three levels, or the last
    level is reached. The env's target presentation and the scripted policy both use it."""

    level: int = 0
    seen: bool = False

    def after_tap(self, touched: bool) -> bool:
        """Record the tap at ``level``; True when this object's tapping is finished."""
        self.seen |= bool(touched)
        self.level += 1
        top_found = not touched and (self.seen or self.level >= 3)
        return top_found or self.level >= MAX_LEVELS


class TapMemory:
    """The target's touch sequence and one TapBuffer per candidate."""

    def __init__(self, num_candidates: int):
        self.num_candidates = num_candidates
        self.target = TapBuffer(center=np.zeros(2))
        self.buffers = [TapBuffer(center=np.zeros(2)) for _ in range(num_candidates)]

    def reset(self, centers: np.ndarray, target: TapBuffer | None = None) -> None:
        """Fresh buffers at these center estimates (and the target's sequence)."""
        if target is not None:
            self.target = target
        self.buffers = [TapBuffer(center=np.array(c, float)) for c in centers]

    def space(self) -> dict[str, spaces.Box]:
        n = self.num_candidates
        return {
            "target_points": spaces.Box(-1.0, 1.0, (SLOTS * 3,), np.float32),
            "target_mask": spaces.Box(0.0, 1.0, (SLOTS,), np.float32),
            "candidate_points": spaces.Box(-1.0, 1.0, (n * SLOTS * 3,), np.float32),
            "candidate_mask": spaces.Box(0.0, 1.0, (n * SLOTS,), np.float32),
            "candidate_centers": spaces.Box(-1.0, 1.0, (2 * n,), np.float32),
            "candidate_taps": spaces.Box(0.0, MAX_TAP_COUNT, (n * MAX_LEVELS,), np.float32),
        }

    def observation(self) -> dict[str, np.ndarray]:
        buffers = self.buffers
        return {
            "target_points": self.target.points.reshape(-1).astype(np.float32),
            "target_mask": self.target.mask.astype(np.float32),
            "candidate_points": np.concatenate([b.points.reshape(-1) for b in buffers]).astype(np.float32),
            "candidate_mask": np.concatenate([b.mask for b in buffers]).astype(np.float32),
            "candidate_centers": np.concatenate([b.center for b in buffers]).astype(np.float32),
            "candidate_taps": np.concatenate([b.level_taps for b in buffers]).astype(np.float32),
        }

    def can_relocalize(self) -> np.ndarray:
        """(N,) bool: candidates whose last tap touched something."""
        return np.array([len(b.last_points) > 0 for b in self.buffers])

    def move_centers(self, centers: np.ndarray) -> None:
        """New center estimates, points kept (joint control follows the occupancy map)."""
        for buffer, center in zip(self.buffers, centers, strict=True):
            buffer.center = center.copy()

    def record_joint_contacts(self, contact: np.ndarray, tips: np.ndarray) -> None:
        """Joint control: each touching fingertip's point goes to the nearest candidate, at the
        tap level nearest the tip's height."""
        centers = np.array([b.center for b in self.buffers])
        for finger in np.flatnonzero(contact):
            j = int(np.argmin(np.linalg.norm(centers - tips[finger, :2], axis=1)))
            level = int(np.clip(round((tips[finger, 2] - TAP_BASE) / TAP_STEP), 0, MAX_LEVELS - 1))
            one = np.zeros(C.NUM_FINGERS, bool)
            one[finger] = True
            self.buffers[j].record(level, one, tips)

    def metrics(self) -> dict:
        return {
            "successful_taps": int(sum(b.successful_taps for b in self.buffers)),
            "taps": int(sum(b.taps for b in self.buffers)),
        }


def tap_object_up(world, buffer: TapBuffer, relocalize: bool = True,
                  gamma: float = GAMMA) -> TapBuffer:
    """The paper's tapping of one object on any World: level by level from the bottom under
    TapProgress's rule, relocalizing after every tap, then lift clear."""
    progress = TapProgress()
    while True:
        level = progress.level
        result = world.tap(buffer.center, level)
        buffer.center = result.center
        buffer.record(level, result.contact, result.tips)
        if relocalize:
            buffer.relocalize(gamma)
        if progress.after_tap(bool(result.contact.any())):
            break
    world.lift_clear()
    return buffer
