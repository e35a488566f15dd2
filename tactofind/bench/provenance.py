"""Where a result came from: the command, the commit, the package versions and the machine."""

from __future__ import annotations

import os
import platform
import shlex
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]  # the checkout (its commit, its committed results)
RESULTS = REPO / "benchmarks/results"
PACKAGES = ("mujoco", "gymnasium", "numpy", "scipy", "scikit-learn", "torch")
# Widest first. The widest a CPU has names the code paths numpy, OpenBLAS and MuJoCo may take
# at run time; results computed on different paths can differ in the last bits.
SIMD_FLAGS = ("avx512f", "avx2", "fma", "sse4_2")


def commit() -> str:
    """The checked-out commit (with ``+dirty`` when tracked files differ, other than the
    results a run is writing in ``benchmarks/results``), or 'unknown'."""
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                             text=True, check=False).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                ".", ":(exclude)benchmarks/results"], cwd=REPO,
                               capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return "unknown"
    return (sha + ("+dirty" if dirty else "")) if sha else "unknown"


def _version(package: str) -> str | None:
    try:
        return version(package)
    except PackageNotFoundError:
        return None


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's model name and widest SIMD extension (from /proc/cpuinfo where there is one),
    else the architecture: records computed on different CPUs may differ in rounding."""
    try:
        info = cpuinfo.read_text()
    except OSError:
        return platform.processor() or platform.machine()
    first: dict[str, str] = {}  # every core repeats its block: the first one answers
    for line in info.splitlines():
        key, _, value = line.partition(":")
        first.setdefault(key.strip(), value.strip())
    flags = set(first.get("flags", "").split())
    widest = next((flag for flag in SIMD_FLAGS if flag in flags), "no SIMD flags listed")
    return f"{platform.machine()}, {first.get('model name', platform.machine())}, {widest}"


def provenance(seeds: str, wall: float, workers: str, extra_packages: tuple = ()) -> list[str]:
    """Markdown bullet lines: command, seeds, commit, versions, machine, workers, wall time."""
    packages = ", ".join(f"{p} {v}" for p in (*PACKAGES, *extra_packages)
                         if (v := _version(p)) is not None)
    cpu = cpu_model()
    return [
        f"- command: `{shlex.join(sys.argv)}`",
        f"- seeds: {seeds}",
        f"- commit: {commit()}",
        f"- versions: Python {platform.python_version()}, {packages}",
        f"- machine: {platform.node()} ({cpu}, {platform.system()}, {os.cpu_count()} CPUs)",
        f"- workers: {workers}",
        f"- wall time: {wall:.0f} s",
    ]


def measured_at_summary(records: list[dict]) -> str:
    """The commits the records were measured at, per row when rows differ; "" when none
    carries one (records written before run_table stamped them)."""
    by_commit: dict[str, list[str]] = {}
    for row in dict.fromkeys(r["row"] for r in records):
        commits = sorted({r.get("commit", "unrecorded") for r in records if r["row"] == row})
        by_commit.setdefault(", ".join(commits), []).append(row)
    if set(by_commit) <= {"unrecorded"}:
        return ""
    if len(by_commit) == 1:
        return next(iter(by_commit))
    return "; ".join(f"{commits} (rows: {', '.join(rows)})" for commits, rows in by_commit.items())


def with_measured_at(lines: list[str], measured_at: str) -> list[str]:
    """The provenance ``lines`` with the commit line naming the commits the records were
    measured at (unchanged when ``measured_at`` is empty)."""
    if not measured_at:
        return lines
    return [f"{line}; the records were measured at {measured_at}" if line.startswith("- commit:")
            else line for line in lines]
