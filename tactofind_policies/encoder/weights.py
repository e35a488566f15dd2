"""Encoder weight files: atomic saving and a loader that checks format, version and architecture.

A weights file is a ``torch.save`` dict: ``format``, ``version``, ``arch``, ``config`` (network
keyword arguments), ``n_rot``/``max_len`` (inference settings), ``state_dict`` and ``meta``
(how it was trained). It loads with ``weights_only=True``, so a file cannot run code. Every
failure to load -- missing, truncated, corrupt, foreign, wrong version or mismatched
architecture -- raises ``EncoderWeightsError`` naming the file and what was expected.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from tactofind_envs.atomic import atomic_path

from .models import ARCHS, TouchEncoder, build_model

FORMAT = "tactofind-touch-encoder"
VERSION = 1
WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
DEFAULT_WEIGHTS = WEIGHTS_DIR / "encoder.pt"
REQUIRED = ("format", "version", "arch", "config", "state_dict")


class EncoderWeightsError(ValueError):
    """A touch-encoder weights file is missing, unreadable or does not match this code."""


def _atomic_write(path: Path, write) -> None:
    """``write(binary file)`` into ``path`` atomically (``tactofind_envs.atomic``)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        write(fh)


def save_weights(path: str | Path, model: torch.nn.Module, arch: str, config: dict,
                 n_rot: int = 3, max_len: int = 256, meta: dict | None = None) -> Path:
    """Write a weights file (and a ``.json`` sidecar with ``meta`` for people) atomically."""
    path = Path(path)
    meta = json.loads(json.dumps(meta or {}, default=str))  # plain types: weights_only loads
    payload = {
        "format": FORMAT, "version": VERSION, "arch": arch, "config": dict(config),
        "n_rot": int(n_rot), "max_len": int(max_len), "meta": meta,
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
    }
    _atomic_write(path, lambda fh: torch.save(payload, fh))
    side = {k: payload[k] for k in ("format", "version", "arch", "config", "n_rot", "max_len")}
    side["meta"] = payload["meta"]
    text = json.dumps(side, indent=2, sort_keys=True, default=str).encode()
    _atomic_write(path.with_suffix(".json"), lambda fh: fh.write(text))
    return path


def read_weights(path: str | Path) -> dict:
    """The checked payload of a weights file (no model built)."""
    path = Path(path)
    if not path.is_file():
        raise EncoderWeightsError(
            f"touch-encoder weights not found: {path}; train some with "
            f"`tactofind encoder train --data DIR` or pass an existing .pt file"
        )
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise EncoderWeightsError(
            f"touch-encoder weights {path} are truncated or corrupt "
            f"({type(exc).__name__}: {exc}); re-download or retrain them"
        ) from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise EncoderWeightsError(f"{path} is not a TactoFind touch-encoder file "
                                  f"(expected format {FORMAT!r})")
    missing = [k for k in REQUIRED if k not in payload]
    if missing:
        raise EncoderWeightsError(f"touch-encoder weights {path} lack fields {missing}")
    if payload["version"] != VERSION:
        raise EncoderWeightsError(f"touch-encoder weights {path} have version "
                                  f"{payload['version']}, this code reads version {VERSION}")
    if payload["arch"] not in ARCHS:
        raise EncoderWeightsError(f"touch-encoder weights {path} have unknown arch "
                                  f"{payload['arch']!r}; known: {sorted(ARCHS)}")
    return payload


def load_encoder(path: str | Path | None = None) -> TouchEncoder:
    """The encoder in ``path`` (default: the shipped weights), ready for ``embed``."""
    path = Path(path) if path is not None else DEFAULT_WEIGHTS
    payload = read_weights(path)
    try:
        model = build_model(payload["arch"], **payload["config"])
        model.load_state_dict(payload["state_dict"], strict=True)
    except (TypeError, RuntimeError, ValueError) as exc:
        raise EncoderWeightsError(
            f"touch-encoder weights {path} do not match the {payload['arch']!r} architecture "
            f"with config {payload['config']}: {exc}"
        ) from exc
    return TouchEncoder(model, payload["arch"], payload["config"],
                        n_rot=payload.get("n_rot", 3), max_len=payload.get("max_len", 256),
                        meta=payload.get("meta"))
