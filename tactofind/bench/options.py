"""Command-line flags generated from a config dataclass's fields (``dataclasses.fields``).

Each field's ``metadata`` carries its help (``help``) and what the command line does
differently from the field's type and default (``flag``, ``choices``, ``metavar``,
``nargs``, ``action``, ``cli_default``, ``from_field``, ``to_field``:
``tactofind_policies.options.option``). The
field's type gives the rest: ``bool`` a switch (``--no-NAME``, "without ...", where the default is True),
``dict`` a JSON object, ``int``, ``float`` and ``str`` (optionally ``| None``) a value.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from typing import NamedTuple


class Flag(NamedTuple):
    """One generated flag: its field, its name and namespace key, ``add_argument``'s keywords,
    and the conversion of its parsed value into the field's."""

    field: str
    flag: str
    dest: str
    kwargs: dict
    to_field: typing.Callable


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


def config_flags(cls) -> list[Flag]:
    """The flags of every field of the dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    flags = []
    for f in dataclasses.fields(cls):
        meta = dict(f.metadata)
        kind = _value_type(hints[f.name])
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        kwargs = {"help": meta.get("help", "")}
        name = f.name.replace("_", "-")
        if kind is bool:
            flag = meta.get("flag", f"--no-{name}" if default else f"--{name}")
            kwargs.update(action="store_true")
            kwargs["help"] = ("without " if default else "") + kwargs["help"]
            to_field = (lambda v: not v) if default else bool
        elif kind is dict:
            flag = meta.get("flag", f"--{name}")
            kwargs.update(default=None)
            to_field = json_object(flag)
        else:
            flag = meta.get("flag", f"--{name}")
            value = meta.get("cli_default", meta.get("from_field", _identity)(default))
            kwargs.update(default=value)
            if kind in (int, float) or (kind is tuple and isinstance(value, int)):
                kwargs["type"] = int if kind is tuple else kind
            choices = meta.get("choices")
            if choices is not None:
                kwargs["choices"] = choices() if callable(choices) else choices
            kwargs.update((key, meta[key]) for key in ("metavar", "nargs", "action") if key in meta)
            if value not in (None, [], ()) and "choices" not in kwargs:
                kwargs["help"] += f" (default: {value})"
            to_field = meta.get("to_field", _identity)
        flag = flag.replace("_", "-")
        flags.append(Flag(f.name, flag, flag[2:].replace("-", "_"), kwargs, to_field))
    return flags


def add_config_arguments(parser, cls) -> list[Flag]:
    """Add a flag per field of ``cls`` to ``parser``; returns the flags."""
    flags = config_flags(cls)
    for flag in flags:
        parser.add_argument(flag.flag, dest=flag.dest, **flag.kwargs)
    return flags


def config_kwargs(cls, args) -> dict:
    """The fields of ``cls`` from a namespace parsed with ``add_config_arguments``
    (ValueError, naming the flag, for a value it cannot convert)."""
    return {flag.field: flag.to_field(getattr(args, flag.dest)) for flag in config_flags(cls)}
