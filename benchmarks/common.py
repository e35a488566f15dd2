"""Adapter for the benchmark scripts not yet moved to ``tactofind.bench.common`` (speed.py,
task_speed.py): the old ``provenance(seeds, wall) -> str`` and ``write_markdown`` on top of the
one shared module. New code imports ``tactofind.bench.common`` directly; delete this file when
no script imports it.
"""

from __future__ import annotations

from pathlib import Path

from tactofind.bench import common as _common
from tactofind_envs.atomic import atomic_write

mean_se = _common.mean_se


def provenance(seeds: str, wall: float, workers: str = "1 process") -> str:
    return "\n".join(_common.provenance(seeds, wall, workers)) + "\n"


def write_markdown(path: Path, lines: list[str]) -> None:
    atomic_write(path, "\n".join(lines) + "\n")
