"""Torch's thread count in benchmark workers."""

from __future__ import annotations


def single_threaded() -> None:
    """One torch thread per worker: the workers are the parallelism, and a fixed thread count
    keeps float reductions (hence every argmax) the same on every backend."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)
