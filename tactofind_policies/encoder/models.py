"""Touch-sequence encoders: pose-invariant input features, a transformer and an LSTM.

A tapping sequence is a sparse point cloud in tap order (points, finger, tap). Features are made
pose-invariant before any network sees them: xy is taken relative to the sequence's centroid and
rotated about z into a canonical frame (z is kept as measured height). The frame is the phase of
the ``n_rot``-fold moment of the xy points (``n_rot=2``: the principal axis; the default 3: the
three radial finger directions of a tapping sequence), defined modulo ``2*pi/n_rot``, so inference
averages the embeddings of the ``n_rot`` frames ``theta + 2*pi*k/n_rot``. That makes embeddings
exactly invariant to rotating the input about z whenever the moment does not vanish; training
augmentation (random frame choice, yaw jitter) keeps them close to invariant when it nearly does.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import torch
from torch import nn

SCALE = 0.05  # metres per feature unit: objects are ~10-15 cm across
TAP_SCALE = 1.0 / 32.0
NUM_FINGERS = 3
FEATURES = 8  # x, y, z, r, finger one-hot (3), tap


def principal_angle(xy: np.ndarray, order: int = 2) -> float:
    """Phase of the ``order``-fold moment of centered xy points: arg(sum (x + iy)^order) / order.

    Order 2 is the major axis of the xy covariance (PCA); order 3 locks onto the three radial
    finger directions of a tapping sequence. The angle rotates with the input and is defined
    modulo 2*pi/order; 0 when the moment vanishes (fewer than two points).
    """
    if len(xy) < 2:
        return 0.0
    moment = np.sum((xy[:, 0] + 1j * xy[:, 1]) ** order)
    return float(np.angle(moment)) / order if abs(moment) > 0 else 0.0


def sequence_features(
    points: np.ndarray,
    finger: np.ndarray,
    tap: np.ndarray,
    angle_offset: float = 0.0,
    max_len: int | None = None,
    rng: np.random.Generator | None = None,
    augment: bool = False,
    frame_order: int = 3,
) -> np.ndarray:
    """Per-contact features (T', FEATURES) in the sequence's canonical frame.

    ``angle_offset`` is added to the canonical angle (``principal_angle`` of ``frame_order``;
    the inference views use offsets ``2*pi*k/frame_order``). With ``augment`` (and
    an ``rng``), contacts are dropped at random, xy gets millimetre jitter and the frame a small
    yaw jitter, as the simulator's own noise would do. Sequences longer than ``max_len`` are
    subsampled (evenly at inference, at random in training), keeping tap order.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    finger = np.asarray(finger, dtype=np.int64).reshape(-1)
    tap = np.asarray(tap, dtype=np.int64).reshape(-1)
    if not (len(points) == len(finger) == len(tap)):
        raise ValueError(
            f"points, finger and tap must have the same length, got "
            f"{len(points)}, {len(finger)}, {len(tap)}"
        )
    n = len(points)
    if augment and rng is not None and n > 4:
        keep = rng.random(n) >= rng.uniform(0.0, 0.3)
        if keep.sum() >= 3:
            points, finger, tap = points[keep], finger[keep], tap[keep]
            n = len(points)
    if max_len is not None and n > max_len:
        if augment and rng is not None:
            idx = np.sort(rng.choice(n, size=max_len, replace=False))
        else:
            idx = np.linspace(0, n - 1, max_len).round().astype(np.int64)
        points, finger, tap = points[idx], finger[idx], tap[idx]
        n = max_len
    xy = points[:, :2] - points[:, :2].mean(axis=0) if n else np.zeros((0, 2))
    if augment and rng is not None:
        xy = xy + rng.normal(0.0, 0.002, size=xy.shape)
    theta = principal_angle(xy, frame_order) + angle_offset
    if augment and rng is not None:
        theta += rng.normal(0.0, 0.15)
    c, s = math.cos(theta), math.sin(theta)
    xr = c * xy[:, 0] + s * xy[:, 1]  # rotate by -theta: major axis onto +x
    yr = -s * xy[:, 0] + c * xy[:, 1]
    feats = np.zeros((n, FEATURES), dtype=np.float32)
    feats[:, 0] = xr / SCALE
    feats[:, 1] = yr / SCALE
    feats[:, 2] = points[:, 2] / SCALE
    feats[:, 3] = np.hypot(xr, yr) / SCALE
    f = np.clip(finger, 0, NUM_FINGERS - 1)
    feats[np.arange(n), 4 + f] = 1.0
    feats[:, 7] = tap * TAP_SCALE
    return feats


def collate(features: list[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
    """Pad feature arrays into (B, L, F) plus lengths (B,); L is at least 1."""
    lengths = torch.tensor([len(f) for f in features], dtype=torch.long)
    width = max(1, int(lengths.max()) if len(features) else 1)
    x = torch.zeros(len(features), width, FEATURES)
    for i, f in enumerate(features):
        if len(f):
            x[i, : len(f)] = torch.from_numpy(f)
    return x, lengths


def _mask(lengths: torch.Tensor, width: int) -> torch.Tensor:
    """Padding mask (B, L): True where a position is padding."""
    return torch.arange(width, device=lengths.device)[None, :] >= lengths[:, None]


class TransformerEncoder(nn.Module):
    """Set-and-sequence transformer over contacts; masked mean+max pooling; unit-norm output."""

    def __init__(self, dim: int = 64, layers: int = 3, heads: int = 4, ff: int = 128,
                 out_dim: int = 64, dropout: float = 0.0):
        super().__init__()
        self.embed = nn.Sequential(nn.Linear(FEATURES, dim), nn.GELU(), nn.Linear(dim, dim))
        layer = nn.TransformerEncoderLayer(
            dim, heads, ff, dropout=dropout, batch_first=True, norm_first=True,
            activation="gelu",
        )
        self.body = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(dim)
        self.head = nn.Sequential(nn.Linear(2 * dim, dim), nn.GELU(), nn.Linear(dim, out_dim))

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        pad = _mask(lengths.clamp(min=1), x.shape[1])
        h = self.norm(self.body(self.embed(x), src_key_padding_mask=pad))
        valid = (~pad).unsqueeze(-1).float()
        mean = (h * valid).sum(1) / valid.sum(1).clamp(min=1.0)
        mx = h.masked_fill(pad.unsqueeze(-1), -1e4).max(1).values
        return nn.functional.normalize(self.head(torch.cat([mean, mx], -1)), dim=-1)


class LSTMEncoder(nn.Module):
    """Bidirectional LSTM over contacts in tap order (the paper's LSTM baseline)."""

    def __init__(self, dim: int = 64, layers: int = 2, out_dim: int = 64, dropout: float = 0.0):
        super().__init__()
        self.embed = nn.Sequential(nn.Linear(FEATURES, dim), nn.GELU())
        self.lstm = nn.LSTM(dim, dim, num_layers=layers, batch_first=True,
                            bidirectional=True, dropout=dropout if layers > 1 else 0.0)
        self.head = nn.Sequential(nn.Linear(2 * dim, dim), nn.GELU(), nn.Linear(dim, out_dim))

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        packed = nn.utils.rnn.pack_padded_sequence(
            self.embed(x), lengths.clamp(min=1).cpu(), batch_first=True, enforce_sorted=False
        )
        _, (h, _) = self.lstm(packed)
        last = torch.cat([h[-2], h[-1]], dim=-1)  # final forward and backward states
        return nn.functional.normalize(self.head(last), dim=-1)


ARCHS = {"transformer": TransformerEncoder, "lstm": LSTMEncoder}


def full_config(arch: str, config: dict | None = None) -> dict:
    """The network's keyword arguments with defaults filled in (stored in weights files)."""
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {sorted(ARCHS)}, got {arch!r}")
    params = inspect.signature(ARCHS[arch].__init__).parameters
    full = {k: p.default for k, p in params.items() if k != "self"}
    unknown = set(config or {}) - set(full)
    if unknown:
        raise ValueError(f"unknown {arch} options {sorted(unknown)}; valid: {sorted(full)}")
    return {**full, **(config or {})}


def build_model(arch: str, **config) -> nn.Module:
    """Instantiate an encoder network by architecture name."""
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {sorted(ARCHS)}, got {arch!r}")
    return ARCHS[arch](**config)


class TouchEncoder:
    """Inference wrapper: tapping sequences in, unit-norm numpy embeddings out.

    Deterministic (eval mode, no augmentation) and z-rotation invariant by canonical-frame view
    averaging. An empty sequence maps to a fixed unit vector (the first basis vector).
    """

    def __init__(self, model: nn.Module, arch: str, config: dict, n_rot: int = 3,
                 max_len: int = 256, meta: dict | None = None):
        self.model = model.eval()
        self.arch, self.config = arch, dict(config)
        self.n_rot, self.max_len = int(n_rot), int(max_len)
        self.meta = dict(meta or {})
        self.dim = int(config.get("out_dim", 64))

    def embed(self, points, finger, tap) -> np.ndarray:
        """Embedding (D,) of one sequence."""
        return self.embed_batch([(points, finger, tap)])[0]

    @torch.no_grad()
    def embed_batch(self, sequences, batch_size: int = 128) -> np.ndarray:
        """Embeddings (B, D) of a list of (points, finger, tap) sequences."""
        out = np.zeros((len(sequences), self.dim), dtype=np.float32)
        out[:, 0] = 1.0
        todo = [i for i, s in enumerate(sequences) if len(np.asarray(s[0]).reshape(-1, 3))]
        offsets = [2.0 * math.pi * k / self.n_rot for k in range(self.n_rot)]
        for start in range(0, len(todo), batch_size):
            chunk = todo[start : start + batch_size]
            # Every view of every sequence in one forward pass (view-major), then summed.
            feats = [sequence_features(*sequences[i], angle_offset=off, max_len=self.max_len,
                                       frame_order=self.n_rot)
                     for off in offsets for i in chunk]
            views = self.model(*collate(feats)).reshape(len(offsets), len(chunk), self.dim)
            out[chunk] = nn.functional.normalize(views.sum(0), dim=-1).numpy()
        return out
