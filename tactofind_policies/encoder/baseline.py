"""A non-learned matcher: a soft histogram of radial distance against height, matched by cosine.

Radius is measured from the sequence's xy centroid and height from its lowest contact, so the
descriptor is exactly invariant to translating the object and rotating it about z. It has the
learned encoder's interface (``embed``/``embed_batch``, unit-norm vectors), so the same evaluation
and the identification policy can use it as a baseline row (nearest neighbour by cosine).
"""

from __future__ import annotations

import numpy as np


class RadialHistogramMatcher:
    """Descriptor: Gaussian-smoothed (radius, height) histogram, square-rooted, unit norm."""

    arch = "radial-histogram"

    def __init__(self, r_max: float = 0.12, z_max: float = 0.24, r_bins: int = 12,
                 z_bins: int = 16, sigma_bins: float = 0.75):
        if r_max <= 0 or z_max <= 0 or r_bins < 1 or z_bins < 1 or sigma_bins <= 0:
            raise ValueError("r_max, z_max, sigma_bins must be > 0 and bins >= 1")
        self.r_centers = (np.arange(r_bins) + 0.5) * (r_max / r_bins)
        self.z_centers = (np.arange(z_bins) + 0.5) * (z_max / z_bins)
        self.r_sigma = sigma_bins * r_max / r_bins
        self.z_sigma = sigma_bins * z_max / z_bins
        self.dim = r_bins * z_bins

    def embed(self, points, finger=None, tap=None) -> np.ndarray:
        """Descriptor (D,) of one sequence; an empty one gives the first basis vector."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(self.dim, dtype=np.float32)
        if len(pts) == 0:
            out[0] = 1.0
            return out
        r = np.hypot(*(pts[:, :2] - pts[:, :2].mean(axis=0)).T)
        z = pts[:, 2] - pts[:, 2].min()
        wr = np.exp(-0.5 * ((r[:, None] - self.r_centers[None]) / self.r_sigma) ** 2)
        wz = np.exp(-0.5 * ((z[:, None] - self.z_centers[None]) / self.z_sigma) ** 2)
        hist = np.sqrt(np.einsum("ni,nj->ij", wz, wr).ravel())
        norm = np.linalg.norm(hist)
        if norm == 0:
            out[0] = 1.0
            return out
        return (hist / norm).astype(np.float32)

    def embed_batch(self, sequences) -> np.ndarray:
        """Descriptors (B, D) of (points, finger, tap) sequences."""
        if not len(sequences):
            return np.zeros((0, self.dim), dtype=np.float32)
        return np.stack([self.embed(*s) for s in sequences])
