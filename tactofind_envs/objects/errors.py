"""The errors of the object pipeline, in one place for loading, building and importing alike."""

from __future__ import annotations


class MeshError(ValueError):
    """A mesh that cannot become an object (empty, open, zero volume...); names its source."""


__all__ = ["MeshError"]
