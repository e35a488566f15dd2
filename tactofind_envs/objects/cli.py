"""``tactofind objects``: build the committed object set, or render a contact sheet of it.

``build [--jobs N] [--out DIR] [--only NAME]`` regenerates every object (or one) of the plan in
parallel worker processes with a progress bar and rewrites ``catalog.json``; the same plan gives
the same bytes; a full build removes object folders the plan no longer names.
``show --split S --out sheet.png`` renders the split's objects with MuJoCo.
"""

from __future__ import annotations

import argparse
import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from tactofind_envs.objects.catalog import (
    SPLITS,
    build_entry,
    default_root,
    plan,
    read_catalog,
    write_catalog,
)

# Families whose objects run coacd go first, so the slow ones do not finish last on one core.
_SLOW_FIRST = ("mug", "cup", "ring", "bottle", "composite")


def _build_one(item, root: str) -> dict:
    return build_entry(item, Path(root))


def build(jobs: int = 2, out: Path | None = None, only: str | None = None,
          progress: bool = True) -> tuple[list[dict], float]:
    """Build the set (or one object) into ``out``; return (entries written, seconds)."""
    root = Path(out or default_root())
    items = plan()
    if only is not None:
        items = [i for i in items if i.name == only]
        if not items:
            raise SystemExit(f"--only {only!r}: no such object in the plan (e.g. {plan()[0].name})")
    items.sort(key=lambda i: _SLOW_FIRST.index(i.family) if i.family in _SLOW_FIRST else 99)
    start = time.perf_counter()
    entries: list[dict] = []
    bar = tqdm(total=len(items), desc="objects", unit="obj", disable=not progress)
    if jobs <= 1 or len(items) == 1:
        for item in items:
            entries.append(build_entry(item, root))
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(_build_one, item, str(root)) for item in items]
            for fut in as_completed(futures):
                entries.append(fut.result())
                bar.update()
    bar.close()
    if only is not None and (root / "catalog.json").exists():
        kept = [e for e in read_catalog(root)["objects"] if e["name"] != only]
        entries_all = kept + entries
    else:
        entries_all = entries
        _remove_stale(root, {e["name"] for e in entries})
    write_catalog(root, entries_all)
    return entries, time.perf_counter() - start


def _remove_stale(root: Path, names: set[str]) -> None:
    """Delete object folders of an earlier plan (only folders that hold just our two files)."""
    for folder in root.iterdir():
        if folder.is_dir() and folder.name not in names and \
                {p.name for p in folder.iterdir()} <= {"visual.obj", "collision.obj"}:
            shutil.rmtree(folder)


def _cmd_build(args: argparse.Namespace) -> int:
    entries, seconds = build(jobs=args.jobs, out=args.out, only=args.only)
    parts = sorted(e["num_parts"] for e in entries)
    print(f"built {len(entries)} objects in {seconds:.1f} s into {args.out or default_root()}; "
          f"parts per object median {parts[len(parts) // 2]}, max {parts[-1]}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from tactofind_envs.objects import load_object_set
    from tactofind_envs.objects.sheet import contact_sheet

    assets = load_object_set(split=args.split, object_set=args.object_set)
    path = contact_sheet(assets, Path(args.out), size=args.size)
    print(f"wrote {path} ({len(assets)} objects)")
    return 0


def add_subcommand(subparsers) -> None:
    """Add ``objects`` with its ``build`` and ``show`` subcommands to the top-level parser."""
    parser = subparsers.add_parser("objects", help="build or inspect the object set")
    sub = parser.add_subparsers(dest="objects_command", required=True)
    p_build = sub.add_parser("build", help="regenerate meshes/ and catalog.json from seeds")
    p_build.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p_build.add_argument("--out", type=Path, default=None, help="output folder (default meshes/)")
    p_build.add_argument("--only", default=None, help="rebuild one object by name")
    p_build.set_defaults(func=_cmd_build)
    p_show = sub.add_parser("show", help="render a contact sheet of a split")
    p_show.add_argument("--split", choices=SPLITS, default="train")
    p_show.add_argument("--object-set", default=None, help="a folder of your own meshes instead")
    p_show.add_argument("--out", default="sheet.png", help="PNG to write")
    p_show.add_argument("--size", type=int, default=160, help="pixels per tile")
    p_show.set_defaults(func=_cmd_show)
