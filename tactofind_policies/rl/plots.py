"""Learning curves: evaluation success rate and return against env steps, mean ± SE over
training seeds, with the scripted policy's level on the same evaluation episodes as a line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import stats

from tactofind_envs.atomic import atomic_path


def _mean_se(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-column mean and ``scipy.stats.sem`` over seeds (a band of zero for one seed)."""
    mean = np.nanmean(rows, axis=0)
    if rows.shape[0] < 2:
        return mean, np.zeros_like(mean)
    return mean, np.asarray(stats.sem(rows, axis=0, nan_policy="omit"), float)


def plot_learning_curve(curves: dict, scripted: dict, path, title: str) -> Path:
    """``curves``: seed -> [(steps, success, return), ...]; ``scripted``: {"is_success",
    "return"} means. Writes a PNG atomically and returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    runs = [np.array(c, float) for c in curves.values() if len(c)]
    length = min((len(r) for r in runs), default=0)
    for ax, col, key, label in ((axes[0], 1, "is_success", "success rate"),
                                (axes[1], 2, "return", "episode return")):
        if length:
            stack = np.stack([r[:length] for r in runs])
            steps = stack[0, :, 0]
            mean, se = _mean_se(stack[:, :, col])
            ax.plot(steps, mean, "o-", color="C0", label=f"learned (mean ± SE, {len(runs)} seeds)")
            ax.fill_between(steps, mean - se, mean + se, color="C0", alpha=0.25)
        level = scripted.get(key, np.nan)
        if np.isfinite(level):
            ax.axhline(level, color="C3", ls="--", label=f"scripted ({level:.2f})")
        ax.set_xlabel("env steps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if key == "is_success":
            ax.set_ylim(-0.05, 1.05)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
