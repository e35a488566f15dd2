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


SAFE_TIP_HEIGHT = 0.23  # m, fingertips clear every object (the set is at most 0.20 m tall)
TABLE_BAND = 0.006  # m, a contact with the tips this close to the table is the table itself


class OccupancyMap:
    """The paper's binary occupancy map H[i, j], filled by guarded probes."""

    def __init__(self, grid: ProbeGrid):
        self.grid = grid
        self.probed = np.zeros(grid.num_cells, bool)
        self.occupied = np.zeros(grid.num_cells, bool)
        self.contact_height = np.zeros(grid.num_cells)

    def probe(self, controller, cell: int):
        """Hand above the cell at a safe height, guarded descent, lift; returns the descent's
        ContactResult. A stop above the table band marks the cell occupied."""
        hand, data = controller.hand, controller.data
        lowest_now = hand.tip_positions(data)[:, 2].min() - C.TIP_RADIUS
        safe_z = float(hand.mount_position(data)[2] + SAFE_TIP_HEIGHT - lowest_now)
        x, y = self.grid.centres[cell]
        controller.move_fingers(C.PROBE_FINGER_POSE)
        controller.move_mount((x, y, safe_z), yaw=0.0)
        result = controller.descend()
        lowest = result.tips[:, 2].min() - C.TIP_RADIUS
        self.probed[cell] = True
        if result.stopped_on_contact and lowest > TABLE_BAND:
            self.occupied[cell] = True
            self.contact_height[cell] = lowest
        controller.move_mount((x, y, safe_z))
        return result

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

    def observation(self) -> dict:
        return {
            "probed": self.probed.astype(np.float32),
            "occupied": self.occupied.astype(np.float32),
            "contact_height": self.contact_height.astype(np.float32),
        }
