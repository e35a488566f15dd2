"""Figures of a retrieval: the occupancy map with centers, and the tapped point clouds."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_occupancy(env, predicted: np.ndarray, truth: np.ndarray, path: Path,
                   when: str = "at the end") -> None:
    """The paper's localization figure: occupied cells, predicted centers (dots), true
    centers (triangles), all as they were ``when`` (said in the title)."""
    grid = env.grid
    n = grid.cells_per_side
    half = n * grid.cell_size / 2
    fig, ax = plt.subplots(figsize=(5, 5))
    image = env.map.occupied.reshape(n, n).T.astype(float)
    ax.imshow(image, origin="lower", extent=(-half, half, -half, half), cmap="Greys", vmin=0,
              vmax=1.6)
    ax.scatter(predicted[:, 0], predicted[:, 1], c="tab:blue", s=60, label="K-means center")
    ax.scatter(truth[:, 0], truth[:, 1], c="tab:red", marker="^", s=70, label="true center then")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"occupancy map, centers {when}", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_taps(env, path: Path) -> None:
    """Contact points of the target (at its known pose) and of every candidate."""
    sequences = [("target (known pose)", env.taps.target)] + [
        (f"candidate {j}", b) for j, b in enumerate(env.taps.buffers)
    ]
    fig = plt.figure(figsize=(3.2 * len(sequences), 3.4))
    for i, (title, buffer) in enumerate(sequences):
        ax = fig.add_subplot(1, len(sequences), i + 1, projection="3d")
        points, finger, _ = buffer.sequence()
        if len(points):
            rel = points - np.r_[points[:, :2].mean(0), 0.0]
            ax.scatter(rel[:, 0], rel[:, 1], rel[:, 2], c=finger, cmap="viridis", s=8)
        ax.set_title(f"{title}\n{len(points)} contacts", fontsize=9)
        ax.set_xlim(-0.1, 0.1)
        ax.set_ylim(-0.1, 0.1)
        ax.set_zlim(0, 0.22)
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
