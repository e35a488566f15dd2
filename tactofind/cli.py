"""The `tactofind` command line: one entry point, one subcommand module per job.

Each module in COMMAND_MODULES exposes ``add_subcommand(subparsers)``, which adds its
parser and sets ``func`` (called with the parsed namespace, returns an exit code).
"""

from __future__ import annotations

import argparse

from tactofind.bench import cli as bench_cli
from tactofind_envs.objects import cli as objects_cli
from tactofind_policies import retrieve_cli
from tactofind_policies.encoder import cli as encoder_cli

COMMAND_MODULES = (retrieve_cli, objects_cli, encoder_cli, bench_cli)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tactofind", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for module in COMMAND_MODULES:
        module.add_subcommand(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
