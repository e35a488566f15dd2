"""The probing grid over the bin floor and the occupancy map it fills (Localize-v1's memory).

The paper's square grid of side delta (5 cm) and its binary occupancy map H[i, j]: a probe
that stops on a fingertip touch above the table band marks its cell occupied. K-means on the
occupied cell centers gives the K object centers.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from tactofind_envs import constants as C
from tactofind_envs.metrics import fast_kmeans_centers, kmeans_centers
from tactofind_envs.world.base import ProbeResult

TABLE_BAND = 0.006  # m, a contact with the tips this close to the table is the table itself


class ProbeGrid:
    """Square cells covering the bin interior; cell i has center ``centers[i]`` (x, y)."""

    def __init__(self, cell_size: float = 0.05):
        if not 0.02 <= cell_size <= 0.25:
            raise ValueError(f"grid_size={cell_size}; valid: 0.02 <= grid_size <= 0.25 (m)")
        self.cell_size = float(cell_size)
        span = 2 * (C.BIN_HALF_SIZE - C.GRID_WALL_MARGIN)
        self.cells_per_side = int(np.floor(span / cell_size + 1e-9))
        offsets = (np.arange(self.cells_per_side) - (self.cells_per_side - 1) / 2) * cell_size
        xs, ys = np.meshgrid(offsets, offsets, indexing="ij")
        self.centers = np.stack([xs.ravel(), ys.ravel()], axis=1)

    @property
    def num_cells(self) -> int:
        return len(self.centers)

    def cell_of(self, xy: np.ndarray) -> int | None:
        """Index of the cell holding point (x, y), or None outside the grid."""
        n = self.cells_per_side
        ij = np.floor((np.asarray(xy)[:2] + n * self.cell_size / 2) / self.cell_size).astype(int)
        if np.any(ij < 0) or np.any(ij >= n):
            return None
        return int(ij[0] * n + ij[1])


class OccupancyMap:
    """Which cells were probed, which touched an object, and at what height."""

    def __init__(self, grid: ProbeGrid):
        self.grid = grid
        self.reset()

    def reset(self) -> None:
        n = self.grid.num_cells
        self.probed = np.zeros(n, bool)
        self.occupied = np.zeros(n, bool)
        self.contact_height = np.zeros(n)
        self._last_cluster: tuple | None = None

    def space(self) -> dict[str, spaces.Box]:
        n = self.grid.num_cells
        return {
            "probed": spaces.Box(0.0, 1.0, (n,), np.float32),
            "occupied": spaces.Box(0.0, 1.0, (n,), np.float32),
            "contact_height": spaces.Box(0.0, 0.5, (n,), np.float32),
        }

    def observation(self) -> dict[str, np.ndarray]:
        return {
            "probed": self.probed.astype(np.float32),
            "occupied": self.occupied.astype(np.float32),
            "contact_height": self.contact_height.astype(np.float32),
        }

    def record_probe(self, cell: int, result: ProbeResult) -> bool:
        """Enter a probe of ``cell``; True when it marked the cell occupied: a fingertip
        reported contact above the table band (a force-guard stop alone marks nothing)."""
        self.probed[cell] = True
        if result.contact.any() and result.stop_height > TABLE_BAND:
            self.occupied[cell] = True
            self.contact_height[cell] = result.stop_height
            return True
        return False

    def mark_contacts(self, contact: np.ndarray, tips: np.ndarray) -> bool:
        """Joint control: cells under touching fingertips; True when a new cell is occupied."""
        changed = False
        for finger in np.flatnonzero(contact):
            cell = self.grid.cell_of(tips[finger, :2])
            if cell is None:
                continue
            height = tips[finger, 2] - C.TIP_RADIUS
            self.probed[cell] = True
            if height > TABLE_BAND and not self.occupied[cell]:
                self.occupied[cell] = True
                self.contact_height[cell] = height
                changed = True
        return changed

    def cluster(self, k: int, fast: bool = False) -> np.ndarray:
        """(k, 2) object centers: K-means on the occupied cells' centers, scikit-learn's
        (``metrics.kmeans_centers``) or with ``fast`` the numpy one (``fast_kmeans_centers``,
        Localize's). The last answer is kept: asking again about the same map (an episode's
        end after its last probe) reuses it."""
        key = (self.occupied.tobytes(), k, fast)
        if self._last_cluster is not None and self._last_cluster[0] == key:
            return self._last_cluster[1].copy()
        points = self.grid.centers[self.occupied]
        centers = fast_kmeans_centers(points, k) if fast else kmeans_centers(points, k)
        self._last_cluster = (key, centers.copy())
        return centers
