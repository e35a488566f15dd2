"""Command-line flags generated from a config dataclass, so no command re-types its flags,
defaults and help.

``option()`` declares a field with its help; ``add_config_arguments(parser, cls)`` adds a flag
per field (``dataclasses.fields``) and ``config_kwargs(cls, args)`` reads the fields back from
the parsed namespace. Each field's ``metadata`` carries its help (``help``) and what the
command line does differently from the field's type and default (``flag``, ``choices``,
``metavar``, ``nargs``, ``action``, ``cli_default``, ``from_field``, ``to_field``,
``aliases``). The field's type gives the rest: ``bool`` a switch (``--no-NAME``, "without
...", where the default is True), ``dict`` a JSON object, ``int``, ``float`` and ``str``
(optionally ``| None``) a value, ``list[int]`` values of that type; a field without a default
is a required flag. An old name of a flag (``aliases``) still parses, hidden from the help.

It imports only the standard library: every command's ``--help`` builds on it, and the
libraries (``tactofind_policies``) share it with the application (``tactofind.bench``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import types
import typing
from dataclasses import MISSING, field
from typing import NamedTuple


def option(default=MISSING, *, help: str, factory=None, **cli):
    """A dataclass field with its command-line ``help``. ``cli`` overrides what the field's
    type and default imply: ``flag``, ``choices`` (a tuple, or a callable giving one),
    ``metavar``, ``nargs``, ``action``, ``cli_default`` (the flag's default, where the command
    line's differs from the library's), ``from_field`` (the field's default as the flag's),
    ``to_field`` (the flag's value as the field's) and ``aliases`` (old names of the flag, still
    parsed, hidden from the help). Without ``default`` or ``factory`` the flag is required."""
    metadata = {"help": help, **cli}
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


class Flag(NamedTuple):
    """One generated flag: its field, its name and namespace key, ``add_argument``'s keywords,
    and the conversion of its parsed value into the field's."""

    field: str
    flag: str
    dest: str
    kwargs: dict
    to_field: typing.Callable
    aliases: tuple = ()


def json_object(flag: str):
    """The parser of a flag's JSON object ({} when not given); ValueError naming the flag."""

    def parse(text: str | None) -> dict:
        if not text:
            return {}
        try:
            value = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"{flag} is not valid JSON ({error})") from None
        if not isinstance(value, dict):
            raise ValueError(f"{flag} must be a JSON object, got {text!r}")
        return value

    return parse


def _value_type(hint):
    """``int`` of ``int | None``; the hint itself otherwise."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        (hint,) = [arg for arg in typing.get_args(hint) if arg is not type(None)]
    return hint


def _identity(value):
    return value


def _item_type(hint):
    """``int`` of ``list[int]`` (or ``tuple[float, ...]``); None for other hints."""
    if typing.get_origin(hint) in (list, tuple):
        args = [arg for arg in typing.get_args(hint) if arg is not Ellipsis]
        if args and args[0] in (int, float):
            return args[0]
    return None


def _default(f: dataclasses.Field):
    """The field's default (its factory's value), MISSING where it has none."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def config_flags(cls) -> list[Flag]:
    """The flags of every field of the dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    flags = []
    for f in dataclasses.fields(cls):
        meta = dict(f.metadata)
        kind = _value_type(hints[f.name])
        default = _default(f)
        kwargs = {"help": meta.get("help", "")}
        name = f.name.replace("_", "-")
        if kind is bool:
            flag = meta.get("flag", f"--no-{name}" if default else f"--{name}")
            kwargs.update(action="store_true")
            kwargs["help"] = ("without " if default else "") + kwargs["help"]
            to_field = (lambda v: not v) if default else bool
        elif kind is dict:
            flag = meta.get("flag", f"--{name}")
            kwargs.update(default=None, metavar=meta.get("metavar", "JSON"))
            to_field = json_object(flag)
        else:
            flag = meta.get("flag", f"--{name}")
            if default is dataclasses.MISSING:
                value = None
                kwargs.update(required=True)
            else:
                value = meta.get("cli_default", meta.get("from_field", _identity)(default))
                kwargs.update(default=value)
            if kind in (int, float) or (kind is tuple and isinstance(value, int)):
                kwargs["type"] = int if kind is tuple else kind
            elif _item_type(kind) is not None:
                kwargs["type"] = _item_type(kind)
            choices = meta.get("choices")
            if choices is not None:
                kwargs["choices"] = choices() if callable(choices) else choices
            kwargs.update((key, meta[key]) for key in ("metavar", "nargs", "action") if key in meta)
            if value not in (None, [], ()) and "choices" not in kwargs:
                kwargs["help"] += f" (default: {value})"
            to_field = meta.get("to_field", _identity)
        flag = flag.replace("_", "-")
        flags.append(Flag(f.name, flag, flag[2:].replace("-", "_"), kwargs, to_field,
                          tuple(meta.get("aliases", ()))))
    return flags


def add_config_arguments(parser, cls) -> list[Flag]:
    """Add a flag per field of ``cls`` to ``parser``, and each old name of a flag as a hidden
    alias of it (no default of its own, so the flag's holds); returns the flags."""
    flags = config_flags(cls)
    for flag in flags:
        parser.add_argument(flag.flag, dest=flag.dest, **flag.kwargs)
        hidden = {k: v for k, v in flag.kwargs.items() if k not in ("default", "required")}
        for alias in flag.aliases:
            parser.add_argument(alias, dest=flag.dest, **{**hidden, "default": argparse.SUPPRESS,
                                                           "help": argparse.SUPPRESS})
    return flags


def config_kwargs(cls, args) -> dict:
    """The fields of ``cls`` from a namespace parsed with ``add_config_arguments``
    (ValueError, naming the flag, for a value it cannot convert)."""
    return {flag.field: flag.to_field(getattr(args, flag.dest)) for flag in config_flags(cls)}
