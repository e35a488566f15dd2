"""Figures of the object set: counts, size on disk, build time, parts, five-object physics speed.

Usage: ``python benchmarks/objects_build.py [--jobs 2] [--skip-build] [--out FILE]``

1. Rebuilds the whole set from its seeds into a scratch folder with ``--jobs`` processes (the
   build time) and compares every file with the committed ``meshes/`` (reproducibility).
2. Counts objects per family and split, the size of ``meshes/`` (bytes on disk and zlib-packed,
   which is what git stores), and collision parts per object (median, max).
3. Times a scene of a table plane plus the five objects with the most collision parts as free bodies
   (dt 0.0025, implicitfast, elliptic cones, impratio 10) for 5 s of simulated time, median of
   three runs, one thread.
Writes a markdown table to ``benchmarks/results/objects.md`` with the command, versions and
machine beside the numbers.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
import zlib
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

from tactofind_envs.atomic import atomic_write
from tactofind_envs.objects import SPLITS, load_object_set
from tactofind_envs.objects.builder.cli import build
from tactofind_envs.objects.builder.settle import place_in_grid, table_scene
from tactofind_envs.objects.catalog import default_root, read_catalog

RESULTS = Path(__file__).resolve().parent / "results" / "objects.md"


def folder_sizes(root: Path) -> tuple[int, int, int]:
    """(files, bytes on disk, bytes after zlib level 6 per file: roughly git's blob size)."""
    files = [p for p in root.rglob("*") if p.is_file()]
    raw = sum(p.stat().st_size for p in files)
    packed = sum(len(zlib.compress(p.read_bytes(), 6)) for p in files)
    return len(files), raw, packed


def compare_trees(a: Path, b: Path) -> list[str]:
    """Relative paths whose bytes differ (or exist on one side only)."""
    rel_a = {p.relative_to(a) for p in a.rglob("*") if p.is_file() and p.name != "README.md"}
    rel_b = {p.relative_to(b) for p in b.rglob("*") if p.is_file() and p.name != "README.md"}
    diff = sorted(str(p) for p in rel_a ^ rel_b)
    diff += sorted(str(p) for p in rel_a & rel_b if (a / p).read_bytes() != (b / p).read_bytes())
    return diff


def five_object_speed(repeats: int = 5, seconds: float = 5.0
                      ) -> tuple[float, float, list[str], int]:
    """Physics steps per second of the five most complex objects on a table.

    Returns the median over repeats of steps per wall second and per CPU second of this
    process (the latter is less distorted when other jobs share the cores), the objects' names
    and the number of contacts at the end.
    """
    assets = [a for s in SPLITS for a in load_object_set(split=s)]
    verts = {e["name"]: sum(e["part_vertices"]) for e in read_catalog()["objects"]}
    heavy = sorted(assets, key=lambda a: (-a.num_parts, -verts[a.name], a.name))[:5]
    model = table_scene([a.build_spec() for a in heavy], table_half=0.4, plane=True).compile()
    spacing = 2 * max(a.stable_poses[0].radius_xy for a in heavy) + 0.01
    nstep = int(round(seconds / model.opt.timestep))
    rates, cpu_rates, ncon = [], [], 0
    for _ in range(repeats):
        data = mujoco.MjData(model)
        place_in_grid(model, data, [(a.stable_poses[0].quat, a.stable_poses[0].z) for a in heavy],
                      spacing)
        start, cpu_start = time.perf_counter(), time.process_time()
        mujoco.mj_step(model, data, nstep=nstep)
        cpu_rates.append(nstep / (time.process_time() - cpu_start))
        rates.append(nstep / (time.perf_counter() - start))
        ncon = int(data.ncon)
    return statistics.median(rates), statistics.median(cpu_rates), [a.name for a in heavy], ncon


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--skip-build", action="store_true", help="do not time a rebuild")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    root = default_root()
    objects = read_catalog(root)["objects"]
    lines = [f"# Object set figures\n\nCommand: `python benchmarks/{Path(__file__).name} "
             f"{' '.join(argv if argv is not None else sys.argv[1:])}`  ",
             f"Date: {datetime.date.today()}; machine: {platform.machine()}, "
             f"{os.cpu_count()} CPUs, {platform.platform()}; Python {platform.python_version()}, "
             f"mujoco {mujoco.__version__}, numpy {np.__version__}  ", ""]
    if not args.skip_build:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as tmp:
            entries, seconds = build(jobs=args.jobs, out=Path(tmp), progress=True)
            diff = compare_trees(Path(tmp), root)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        lines += [f"Full rebuild of {len(entries)} objects with --jobs {args.jobs}: "
                  f"**{seconds:.0f} s** wall, {cpu:.0f} s CPU in the workers (load average "
                  f"{load:.1f} at the start, on a machine shared with other jobs); files "
                  f"differing from the committed meshes/: **{len(diff)}** {diff[:5] or ''}",
                  ""]
    elif args.out.exists():  # keep the last measured build figures beside the new ones
        kept = [ln for ln in args.out.read_text().splitlines() if ln.startswith("Full rebuild")]
        lines += [f"{kept[0].split(' (kept from')[0]} (kept from the previous run)", ""] if kept \
            else []
    counts = Counter((e["family"], e["split"]) for e in objects)
    families = sorted({e["family"] for e in objects})
    lines += ["| family | " + " | ".join(SPLITS) + " | total |", "|---" * (len(SPLITS) + 2) + "|"]
    for fam in families:
        row = [counts[(fam, s)] for s in SPLITS]
        lines.append(f"| {fam} | " + " | ".join(map(str, row)) + f" | {sum(row)} |")
    totals = [sum(counts[(f, s)] for f in families) for s in SPLITS]
    lines += ["| **all** | " + " | ".join(map(str, totals)) + f" | {sum(totals)} |", ""]
    nfiles, raw, packed = folder_sizes(root)
    parts = [e["num_parts"] for e in objects]
    verts = [v for e in objects for v in e["part_vertices"]]
    faces = [e["visual_faces"] for e in objects]
    lines += [f"meshes/: {nfiles} files, {raw / 1e6:.1f} MB on disk, {packed / 1e6:.1f} MB "
              "zlib-packed (git blobs)  ",
              f"Collision parts per object: median {statistics.median(parts):g}, max {max(parts)}; "
              f"vertices per part: median {statistics.median(verts):g}, max {max(verts)}  ",
              f"Visual triangles per object: median {statistics.median(faces):g}, max {max(faces)}",
              ""]
    load = os.getloadavg()[0]
    rate, cpu_rate, names, ncon = five_object_speed()
    lines += [f"Five-object scene ({', '.join(names)}: the most collision parts and vertices; "
              "table plane, free bodies, dt 0.0025, implicitfast, elliptic, impratio 10; 5 s simulated, "
              f"median of 5, one thread; load average {load:.1f}): **{rate:,.0f} steps/s** wall "
              f"({rate * 0.0025:.0f}x real time), {cpu_rate:,.0f} steps per CPU second; "
              f"{ncon} contacts at rest", ""]
    text = "\n".join(lines)
    atomic_write(args.out, text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
