"""The probing grid over the bin floor (the paper's square grid of side delta = 5 cm)."""

from __future__ import annotations

import numpy as np

from tactofind_envs import constants as C


class ProbeGrid:
    """Square cells covering the bin interior; cell i has centre ``centres[i]`` (x, y)."""

    def __init__(self, cell_size: float = 0.05):
        if not 0.02 <= cell_size <= 0.25:
            raise ValueError(f"grid_size={cell_size}; valid: 0.02 <= grid_size <= 0.25 (m)")
        self.cell_size = float(cell_size)
        span = 2 * (C.BIN_HALF_SIZE - C.GRID_WALL_MARGIN)
        self.cells_per_side = int(np.floor(span / cell_size + 1e-9))
        offsets = (np.arange(self.cells_per_side) - (self.cells_per_side - 1) / 2) * cell_size
        xs, ys = np.meshgrid(offsets, offsets, indexing="ij")
        self.centres = np.stack([xs.ravel(), ys.ravel()], axis=1)

    @property
    def num_cells(self) -> int:
        return len(self.centres)

    def cell_of(self, xy: np.ndarray) -> int | None:
        """Index of the cell holding point (x, y), or None outside the grid."""
        n = self.cells_per_side
        ij = np.floor((np.asarray(xy)[:2] + n * self.cell_size / 2) / self.cell_size).astype(int)
        if np.any(ij < 0) or np.any(ij >= n):
            return None
        return int(ij[0] * n + ij[1])
