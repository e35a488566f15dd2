"""The `tactofind` command line: one entry point, one subcommand module per job.

Each module listed in COMMAND_MODULES exposes ``add_subcommand(subparsers)``, which adds its
parser and sets ``func`` (called with the parsed namespace, returns an exit code).
"""

from __future__ import annotations

import argparse
import importlib

COMMAND_MODULES = [
    "tactofind_policies.retrieve_cli",
    "tactofind_envs.objects.cli",
    "tactofind_policies.encoder.cli",
    "tactofind_policies.bench_cli",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tactofind", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).add_subcommand(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
