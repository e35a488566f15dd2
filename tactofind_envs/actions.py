"""ActionLayout: the one map between a task's flat ``Discrete`` index and its macro actions.

A task's primitive action space is a sequence of named segments, each a grid of indices with
named axes, for example Identify-v1 with N candidates::

    ActionLayout([("tap", {"candidate": N, "level": 20}),
                  ("relocalize", {"candidate": N}), ("declare", {"candidate": N})])

``encode("tap", j, h)`` gives the flat index, ``decode(a)`` the name and indices back,
``mask({...})`` the boolean mask that ``action_masks()`` returns, ``describe(a)`` a readable
name. The env, the scripted and learned policies and the command line all use the layout the
env exposes as ``env.unwrapped.action_layout``, so no offset is computed twice.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from gymnasium import spaces


class ActionLayout:
    """Named segments of a flat discrete action space (see the module docstring)."""

    def __init__(self, segments: Sequence[tuple[str, Mapping[str, int]]]):
        self.names = tuple(name for name, _ in segments)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"segment names repeat: {self.names}")
        self.axes = {name: tuple(axes) for name, axes in segments}
        self.shapes = {name: tuple(int(s) for s in axes.values()) for name, axes in segments}
        sizes = [int(np.prod(self.shapes[name])) for name in self.names]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.starts = dict(zip(self.names, starts[:-1].tolist(), strict=True))
        self.size = int(starts[-1])

    def space(self) -> spaces.Discrete:
        return spaces.Discrete(self.size)

    def encode(self, name: str, *index: int) -> int:
        """Flat action index of segment ``name`` at ``index`` (one int per segment axis)."""
        shape = self.shapes[name]
        if len(index) != len(shape):
            raise ValueError(f"action {name!r} takes {len(shape)} indices {shape}, got {index}")
        return self.starts[name] + int(np.ravel_multi_index(index, shape)) if shape else self.starts[name]

    def decode(self, action: int) -> tuple[str, tuple[int, ...]]:
        """(segment name, indices) of a flat action index."""
        action = int(action)
        if not 0 <= action < self.size:
            raise ValueError(f"action {action} is outside 0..{self.size - 1}")
        for name in reversed(self.names):
            if action >= self.starts[name]:
                offset = action - self.starts[name]
                shape = self.shapes[name]
                return name, tuple(int(i) for i in np.unravel_index(offset, shape)) if shape else ()
        raise AssertionError("unreachable")

    def segment(self, name: str) -> slice:
        """The flat indices of segment ``name`` as a slice."""
        start = self.starts[name]
        return slice(start, start + int(np.prod(self.shapes[name])))

    def mask(self, valid: Mapping[str, bool | np.ndarray]) -> np.ndarray:
        """Boolean mask over all actions; ``valid[name]`` is a bool or an array of the segment's
        shape. Segments not named are valid."""
        out = np.ones(self.size, bool)
        for name, value in valid.items():
            out[self.segment(name)] = np.broadcast_to(value, self.shapes[name]).reshape(-1)
        return out

    def describe(self, action: int) -> str:
        """A readable name, e.g. ``tap(candidate=2, level=5)``."""
        name, index = self.decode(action)
        args = ", ".join(f"{axis}={i}" for axis, i in zip(self.axes[name], index, strict=True))
        return f"{name}({args})"

    def __repr__(self) -> str:
        parts = ", ".join(f"{n}{self.shapes[n]}" for n in self.names)
        return f"ActionLayout({parts}; {self.size} actions)"
