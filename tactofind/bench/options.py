"""Command-line flags generated from a config dataclass's fields: the application's name for
:mod:`tactofind_policies.options`, where the generator lives beside ``option()`` so that the
library subcommands (``retrieve``, ``encoder``), which may not import this package, use it too.
"""

from tactofind_policies.options import (
    Flag,
    add_config_arguments,
    config_flags,
    config_kwargs,
    json_object,
    option,
)

__all__ = ["Flag", "add_config_arguments", "config_flags", "config_kwargs", "json_object",
           "option"]
