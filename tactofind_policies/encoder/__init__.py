"""The contrastive touch encoder: tapping sequences to unit-norm embeddings for identification.

``load_encoder()`` gives the shipped weights (``load_encoder(path)`` another file);
``enc.embed(points, finger, tap)`` embeds one sequence and ``enc.embed_batch([...])`` many. The
non-learned baseline with the same interface is ``baseline.RadialHistogramMatcher``.

The names below are imported on first use (PEP 562), so the command line
(``encoder.cli``, ``encoder.config``) builds its flags without importing torch.
"""

from __future__ import annotations

import importlib

# public name -> the submodule that defines it
_HOMES = {
    "DEFAULT_WEIGHTS": "weights", "EncoderWeightsError": "weights", "load_encoder": "weights",
    "RadialHistogramMatcher": "baseline", "TouchEncoder": "models",
}
__all__ = sorted(_HOMES)


def __getattr__(name: str):
    """``tactofind_policies.encoder.NAME``: the name from its submodule, imported now."""
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
