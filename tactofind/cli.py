"""The `tactofind` command line: one entry point, one subcommand module per job.

Each module of ``COMMANDS`` exposes ``add_subcommand(subparsers)``, which adds its parser and
sets ``func`` (called with the parsed namespace, returns an exit code). A module is imported
only when its command is parsed or asked for help, so ``tactofind --help`` and
``tactofind --version`` import no heavy library (torch, SB3, MuJoCo, scikit-learn). Every
command also gets ``args.make_pool`` (:func:`tactofind.jobs.make_pool`): the library
subcommands may not import this package, and use it for their ``--backend local|ray``.
"""

from __future__ import annotations

import argparse
import importlib
import os
from importlib.metadata import PackageNotFoundError, version

from tactofind.jobs import make_pool

# command -> (its module, its one-line help in `tactofind --help`)
COMMANDS = {
    "retrieve": ("tactofind_policies.retrieve_cli", "run the full retrieval on a default scene"),
    "objects": ("tactofind_envs.objects.builder.cli",
                "build or inspect the object set, import your own meshes"),
    "encoder": ("tactofind_policies.encoder.cli", "touch encoder: dataset, training, evaluation"),
    "bench": ("tactofind.bench.cli", "benchmarks: the paper's tables, learned vs scripted"),
    "record": ("tactofind.record", "record episodes of a policy as a Minari dataset"),
}


class _Into:
    """Stands in for the subparsers action in a module's ``add_subcommand``: its
    ``add_parser`` fills the command's parser that already exists."""

    def __init__(self, parser: argparse.ArgumentParser):
        self.parser = parser

    def add_parser(self, name: str, **kwargs) -> argparse.ArgumentParser:
        kwargs.pop("help", None)  # the help line is COMMANDS'
        for key, value in kwargs.items():
            setattr(self.parser, key, value)
        return self.parser


class LazyCommandParser(argparse.ArgumentParser):
    """A command's parser whose flags its module adds the first time it parses or formats
    help; parsers without a module (nested commands) behave as ``ArgumentParser``."""

    def __init__(self, *args, module: str | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self._module = module

    def _load(self) -> None:
        if self._module is not None:
            name, self._module = self._module, None
            importlib.import_module(name).add_subcommand(_Into(self))

    def parse_known_args(self, args=None, namespace=None):
        self._load()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self._load()
        return super().format_help()

    def format_usage(self) -> str:
        self._load()
        return super().format_usage()


def package_version() -> str:
    """The installed distribution's version (importlib.metadata)."""
    try:
        return version("tactofind")
    except PackageNotFoundError:  # a source tree that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The whole command line; each command's flags are added when it is used."""
    parser = argparse.ArgumentParser(prog="tactofind", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    subparsers = parser.add_subparsers(dest="command", required=True,
                                       parser_class=LazyCommandParser)
    for name, (module, help_text) in COMMANDS.items():
        subparsers.add_parser(name, help=help_text, module=module)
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
