"""Contrastive objectives on unit-norm embeddings: InfoNCE (ours) and triplet (the baseline).

Both take a batch of embeddings ``z`` (N, D) with integer object ``labels`` (N,), where every
object in the batch appears at least twice (two or more poses). Positives are other poses of the
same object; negatives are every other object in the batch, as in the paper's formula.
"""

from __future__ import annotations

import torch
from torch import nn


def _pairs(labels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(positive mask, self mask), both (N, N) bool."""
    same = labels[:, None] == labels[None, :]
    eye = torch.eye(len(labels), dtype=torch.bool, device=labels.device)
    return same & ~eye, eye


def info_nce(z: torch.Tensor, labels: torch.Tensor, temperature: float = 0.1) -> torch.Tensor:
    """Multi-positive InfoNCE (SupCon form): mean over anchors of -log p(positive | anchor).

    The softmax of each anchor runs over every other sample in the batch; each positive of the
    anchor contributes a term, averaged per anchor. Anchors without a positive are skipped.
    """
    if temperature <= 0:
        raise ValueError(f"temperature must be positive, got {temperature}")
    pos, eye = _pairs(labels)
    logits = (z @ z.T) / temperature
    logits = logits.masked_fill(eye, float("-inf"))
    log_prob = logits - torch.logsumexp(logits, dim=1, keepdim=True)
    n_pos = pos.sum(1)
    has = n_pos > 0
    if not bool(has.any()):
        raise ValueError("info_nce needs at least one object with two samples in the batch")
    per_anchor = -(log_prob.masked_fill(~pos, 0.0).sum(1)[has] / n_pos[has])
    return per_anchor.mean()


def triplet(z: torch.Tensor, labels: torch.Tensor, margin: float = 0.2) -> torch.Tensor:
    """Batch-hard triplet loss on cosine distance (FaceNet's form, the paper's baseline).

    For each anchor: the farthest positive and the nearest negative in the batch,
    ``max(0, d(a, p) - d(a, n) + margin)`` with ``d = 1 - cos``.
    """
    pos, eye = _pairs(labels)
    neg = ~(pos | eye)
    dist = 1.0 - z @ z.T
    has = pos.any(1) & neg.any(1)
    if not bool(has.any()):
        raise ValueError("triplet needs two objects, one with two samples, in the batch")
    hardest_pos = dist.masked_fill(~pos, float("-inf")).max(1).values
    hardest_neg = dist.masked_fill(~neg, float("inf")).min(1).values
    return nn.functional.relu(hardest_pos - hardest_neg + margin)[has].mean()


LOSSES = {"infonce": info_nce, "triplet": triplet}


def get_loss(name: str):
    """The loss function registered under ``name``."""
    if name not in LOSSES:
        raise ValueError(f"loss must be one of {sorted(LOSSES)}, got {name!r}")
    return LOSSES[name]
