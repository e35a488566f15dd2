"""The contrastive touch encoder: tapping sequences to unit-norm embeddings for identification.

``load_encoder()`` gives the shipped weights (``load_encoder(path)`` another file);
``enc.embed(points, finger, tap)`` embeds one sequence and ``enc.embed_batch([...])`` many. The
non-learned baseline with the same interface is ``baseline.RadialHistogramMatcher``.
"""

from .baseline import RadialHistogramMatcher
from .models import TouchEncoder
from .weights import DEFAULT_WEIGHTS, EncoderWeightsError, load_encoder

__all__ = [
    "DEFAULT_WEIGHTS",
    "EncoderWeightsError",
    "RadialHistogramMatcher",
    "TouchEncoder",
    "load_encoder",
]
