"""``tactofind objects``: build the committed set, render a contact sheet, import user meshes.

``build [--workers N] [--out DIR] [--only NAME]`` regenerates every object (or one) of the plan
in parallel worker processes with a progress bar and rewrites ``catalog.json``; the same plan
gives the same bytes; a full build removes object folders the plan no longer names.
``show --object-split S --out sheet.png`` renders the split's objects with MuJoCo.
``import FOLDER [--rescale M] [--workers N] [--timeout S] [--strict] [--out DIR]`` imports a
folder of the user's meshes into the cache (``$TACTOFIND_CACHE``) in isolated workers, prints
the summary table and writes ``DIR/import_report.md``, ``DIR/import_report.json`` and
``DIR/sheet.png``. Exit status: 0 when every mesh was imported or reported as refused; 1 when a
mesh failed (every method crashed or timed out) or, with ``--strict``, when any mesh needed a
fallback or was refused; 2 for bad arguments (a missing folder, a bad value).

``build`` and ``import`` take ``--backend local|ray [--address A]``, one unit of work per object
(build) or mesh (import): ``local`` (the default) runs ``--workers`` processes here (``--jobs``
is the same option, its older name); ``ray`` runs one Ray task per unit on an embedded Ray of
``--workers`` CPUs, or on the cluster ``--address`` names. Ray tasks send their files back and
only this process writes ``--out`` or the cache, so every backend writes the same bytes and
records. The pools are ``tactofind.jobs``', which this library may not import: the ``tactofind``
command hands them over as ``args.make_pool``.
"""

from __future__ import annotations

import argparse
import contextlib
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tactofind_envs.atomic import atomic_write
from tactofind_envs.extras import import_extra
from tactofind_envs.objects.builder.plan import build_entry, plan, write_catalog
from tactofind_envs.objects.catalog import SPLITS, default_root, read_catalog

tqdm = import_extra("tqdm", "objects").tqdm

# Families whose objects run coacd go first, so the slow ones do not finish last on one core.
_SLOW_FIRST = ("mug", "cup", "ring", "bottle", "composite")
BACKENDS = ("local", "ray")  # tactofind.jobs.BACKENDS (this library may not import it)


def _build_unit(item) -> tuple[dict, dict[str, bytes]]:
    """Build one object in a private folder: (its entry, its files by path under the root).
    The caller writes the files, so a worker on another machine needs no shared disk."""
    with tempfile.TemporaryDirectory(prefix="tactofind-build-") as tmp:
        entry = build_entry(item, Path(tmp))
        files = {p.relative_to(tmp).as_posix(): p.read_bytes()
                 for p in sorted(Path(tmp).rglob("*")) if p.is_file()}
    return entry, files


def _serial_map(fn, items):
    for i, item in enumerate(items):
        yield i, fn(item)


def _process_map(jobs: int):
    """A map over ``jobs`` processes, for callers without the application's pools."""
    def map_fn(fn, items):
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
    return map_fn


def build(jobs: int = 2, out: Path | None = None, only: str | None = None,
          progress: bool = True, map_fn=None) -> tuple[list[dict], float]:
    """Build the set (or one object) into ``out``; return (entries written, seconds).

    ``map_fn(fn, items)`` yielding ``(index, fn(items[index]))`` in any order (a pool of
    ``tactofind.jobs``) runs the objects; without it, ``jobs`` local processes do."""
    root = Path(out or default_root())
    items = plan()
    if only is not None:
        items = [i for i in items if i.name == only]
        if not items:
            raise SystemExit(f"--only {only!r}: no such object in the plan (e.g. {plan()[0].name})")
    items.sort(key=lambda i: _SLOW_FIRST.index(i.family) if i.family in _SLOW_FIRST else 99)
    if map_fn is None:
        map_fn = _serial_map if jobs <= 1 or len(items) == 1 else _process_map(jobs)
    start = time.perf_counter()
    entries: list[dict] = []
    bar = tqdm(total=len(items), desc="objects", unit="obj", disable=not progress)
    for _, (entry, files) in map_fn(_build_unit, items):
        for rel, data in files.items():
            atomic_write(root / rel, data)
        entries.append(entry)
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


def _pool(args: argparse.Namespace, command: str):
    """The pool ``--backend`` asks for, as a context manager: one of the application's pools
    (``args.make_pool``), or None for this library's own local workers."""
    make_pool = getattr(args, "make_pool", None)
    if args.backend == "local" and args.address:
        raise ValueError("--address names a Ray cluster: use it with --backend ray")
    if args.backend == "ray" and make_pool is None:
        raise ValueError("--backend ray needs the `tactofind` command (tactofind.jobs)")
    if make_pool is None or (args.backend == "local" and command == "import"):
        return contextlib.nullcontext()  # import: its own isolated workers are the local pool
    return make_pool(args.backend, args.jobs, args.address)


def _cmd_build(args: argparse.Namespace) -> int:
    try:
        chosen = _pool(args, "build")
    except (ValueError, RuntimeError, ConnectionError) as err:
        print(f"tactofind objects build: {err}", file=sys.stderr)
        return 2
    with chosen as pool:
        entries, seconds = build(jobs=args.jobs, out=args.out, only=args.only,
                                 map_fn=pool.imap_unordered if pool else None)
        workers = pool.describe() if pool else f"{args.jobs} worker processes"
    parts = sorted(e["num_parts"] for e in entries)
    print(f"built {len(entries)} objects in {seconds:.1f} s into {args.out or default_root()} "
          f"({workers}); parts per object median {parts[len(parts) // 2]}, max {parts[-1]}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from tactofind_envs.objects import load_object_set
    from tactofind_envs.objects.builder.sheet import contact_sheet

    assets = load_object_set(split=args.split, object_set=args.object_set)
    path = contact_sheet(assets, Path(args.out), size=args.size)
    print(f"wrote {path} ({len(assets)} objects)")
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    import shlex

    from tactofind_envs.objects.builder.importer import import_folder
    from tactofind_envs.objects.builder.report import summary_table, write_report
    from tactofind_envs.objects.errors import MeshError

    folder = Path(args.folder)
    if not folder.exists():
        print(f"tactofind objects import: FOLDER {str(folder)!r} does not exist", file=sys.stderr)
        return 2
    try:
        with _pool(args, "import") as pool:
            result = import_folder(folder, rescale=args.rescale, timeout=args.timeout,
                                   jobs=pool.workers if pool else args.jobs,
                                   map_fn=pool.imap_unordered if pool else None)
    except (ValueError, FileNotFoundError) as err:  # MeshError too: a folder with no mesh
        print(f"tactofind objects import: {err}", file=sys.stderr)
        return 2 if not isinstance(err, MeshError) else 1
    except (RuntimeError, ConnectionError) as err:  # Ray missing, or its cluster unreachable
        print(f"tactofind objects import: {err}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("import_report")
    paths = write_report(result, out, command=shlex.join(["tactofind", *sys.argv[1:]]),
                         sheet=not args.no_sheet)
    print(summary_table(result))
    failed = [r for r in result.reports if r.status == "failed"]
    flagged = [r for r in result.reports if r.fallback or r.status == "refused"]
    usable = sum(r.usable for r in result.reports)
    print(f"{usable} of {len(result.reports)} meshes usable in {result.seconds:.1f} s "
          f"({result.jobs} workers); wrote {', '.join(str(p) for p in paths)}")
    for r in failed:
        print(f"FAILED {r.files[0]}: {r.reason}", file=sys.stderr)
    if args.strict and flagged:
        print(f"--strict: {len(flagged)} mesh(es) needed a fallback or were refused: "
              f"{', '.join(r.name for r in flagged)}", file=sys.stderr)
        return 1
    return 1 if failed else 0


def _positive(kind):
    def parse(text: str):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{text!r}: must be > 0")
        return value
    return parse


def _add_backend_arguments(parser, workers_default: int | None, workers_help: str) -> None:
    """--workers, --backend and --address, as ``tactofind.jobs`` defines them (``--jobs``: a
    hidden deprecated alias of --workers)."""
    parser.add_argument("--workers", dest="jobs", type=_positive(int), default=workers_default,
                        metavar="N", help=f"worker processes (local) or CPUs of the embedded "
                                          f"Ray ({workers_help})")
    parser.add_argument("--jobs", dest="jobs", type=_positive(int), default=argparse.SUPPRESS,
                        help=argparse.SUPPRESS)  # deprecated: the old name of --workers
    parser.add_argument("--backend", default="local", choices=BACKENDS,
                        help="local: worker processes here (default); ray: one Ray task per "
                             "unit")
    parser.add_argument("--address", default=None,
                        help="Ray cluster to join ('auto' after `ray start --head`); without "
                             "it --backend ray starts an embedded local Ray")


def add_subcommand(subparsers) -> None:
    """Add ``objects`` with its ``build``, ``show`` and ``import`` subcommands."""
    parser = subparsers.add_parser("objects", help="build or inspect the object set, "
                                                   "import your own meshes")
    sub = parser.add_subparsers(dest="objects_command", required=True)
    p_build = sub.add_parser("build", help="regenerate meshes/ and catalog.json from seeds")
    _add_backend_arguments(p_build, 2, "default 2")
    p_build.add_argument("--out", type=Path, default=None, help="output folder (default meshes/)")
    p_build.add_argument("--only", default=None, help="rebuild one object by name")
    p_build.set_defaults(func=_cmd_build)
    p_show = sub.add_parser("show", help="render a contact sheet of a split")
    p_show.add_argument("--object-split", dest="split", choices=SPLITS, default="train",
                        help="the object split to show (default train)")
    p_show.add_argument("--split", dest="split", choices=SPLITS, default=argparse.SUPPRESS,
                        help=argparse.SUPPRESS)  # deprecated: the old name of --object-split
    p_show.add_argument("--object-set", default=None, help="a folder of your own meshes instead")
    p_show.add_argument("--out", default="sheet.png", help="PNG to write")
    p_show.add_argument("--size", type=int, default=160, help="pixels per tile")
    p_show.set_defaults(func=_cmd_show)
    p_imp = sub.add_parser("import", help="import a folder of your own meshes into the cache")
    p_imp.add_argument("folder", help="folder of OBJ/STL/PLY/GLB/OFF files or sub-folders")
    p_imp.add_argument("--rescale", type=_positive(float), default=None, metavar="M",
                       help="scale each mesh so its largest dimension is M metres (0.005-1)")
    _add_backend_arguments(p_imp, None, "default: all cores")
    p_imp.add_argument("--timeout", type=_positive(float), default=120.0, metavar="S",
                       help="time limit per mesh in seconds, all methods together (default 120)")
    p_imp.add_argument("--strict", action="store_true",
                       help="exit 1 when any mesh needed a fallback or was refused")
    p_imp.add_argument("--out", default=None, metavar="DIR",
                       help="folder for import_report.md/.json and sheet.png "
                            "(default ./import_report)")
    p_imp.add_argument("--no-sheet", action="store_true", help="skip the contact sheet")
    p_imp.set_defaults(func=_cmd_import)
