"""Which scene seeds are for what: development (tuning, demonstrations) below
``EVAL_SEED_START``; published tables and every evaluation of a learned agent from it up."""

from __future__ import annotations

EVAL_SEED_START = 1_000_000
# Learning curves (and any comparison between agent variants) evaluate here: development
# seeds, so a checkpoint or a variant is never chosen on the seeds its score is published on.
CURVE_SEED_START = 900_000
