"""Shared bits of the benchmark scripts: provenance header and mean +- standard error."""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib.metadata import version
from multiprocessing import Pool
from pathlib import Path

import numpy as np


def mean_se(values) -> tuple[float, float]:
    values = np.asarray(values, float)
    if len(values) == 0:
        return float("nan"), float("nan")
    se = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
    return float(values.mean()), float(se)


def write_markdown(path: Path, lines: list[str]) -> None:
    """Write a results file atomically (temp name, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def parallel(fn, jobs: list, n_jobs: int = 2):
    """Yield fn(job) for every job, computed by ``n_jobs`` worker processes, in order."""
    with Pool(n_jobs) as pool:
        yield from pool.imap(fn, jobs)


def provenance(seeds: str, wall: float) -> str:
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()
    except OSError:
        commit = "unknown"
    packages = ", ".join(f"{p} {version(p)}" for p in ("mujoco", "gymnasium", "numpy", "scikit-learn"))
    cpu = platform.processor() or platform.machine()
    return (
        f"- command: `{' '.join([sys.executable.split('/')[-1]] + sys.argv)}`\n"
        f"- seeds: {seeds}\n- commit: {commit}\n- versions: Python {platform.python_version()}, "
        f"{packages}\n- machine: {platform.node()} ({cpu}, {platform.system()}), "
        f"2 worker processes\n- wall time: {wall:.0f} s\n"
    )
