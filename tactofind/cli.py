"""The `tactofind` command line: one entry point, one subcommand module per job.

Each module of ``command_modules()`` exposes ``add_subcommand(subparsers)``, which adds its
parser and sets ``func`` (called with the parsed namespace, returns an exit code). Every command
also gets ``args.make_pool`` (:func:`tactofind.jobs.make_pool`): the library subcommands may not
import this package, and use it for their ``--backend local|ray``.
"""

from __future__ import annotations

import argparse
import os

from tactofind.jobs import make_pool


def command_modules() -> tuple:
    """The subcommand modules (imported here, so ``main`` can set MUJOCO_GL before mujoco)."""
    from tactofind.bench import cli as bench_cli
    from tactofind_envs.objects.builder import cli as objects_cli
    from tactofind_policies import retrieve_cli
    from tactofind_policies.encoder import cli as encoder_cli

    return (retrieve_cli, objects_cli, encoder_cli, bench_cli)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tactofind", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for module in command_modules():
        module.add_subcommand(subparsers)
    parser.set_defaults(make_pool=make_pool)
    return parser


def main(argv: list[str] | None = None) -> int:
    # Headless rendering (contact sheets, videos) needs EGL chosen before mujoco loads; the
    # command line, not the libraries, makes that choice, and only when the user did not.
    os.environ.setdefault("MUJOCO_GL", "egl")
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
