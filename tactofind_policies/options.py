"""Config fields that carry their command-line help, so a command line is generated from the
config dataclass (``tactofind.bench.options``) instead of re-typing its flags and defaults."""

from __future__ import annotations

from dataclasses import MISSING, field


def option(default=MISSING, *, help: str, factory=None, **cli):
    """A dataclass field with its command-line ``help``. ``cli`` overrides what the field's
    type and default imply: ``flag``, ``choices`` (a tuple, or a callable giving one),
    ``metavar``, ``nargs``, ``action``, ``cli_default`` (the flag's default, where the command
    line's differs from the library's), ``from_field`` (the field's default as the flag's) and
    ``to_field`` (the flag's value as the field's)."""
    metadata = {"help": help, **cli}
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)
