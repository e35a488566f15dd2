"""Learned policies: Stable-Baselines3 agents trained and benchmarked against the scripted ones.

``train_and_evaluate(RLConfig(task=..., algo=..., control=..., steps=...))`` trains one agent per
seed (``train_seed``: one unit per seed, for a process pool or Ray) and scores learned and
scripted policies on the same seeded episodes; ``plot_learning_curve`` draws the curve, and the
application's ``tactofind.bench.rl.write_report`` writes ``benchmarks/results/rl_*.md``.

The names below are imported on first use (PEP 562), so importing a light submodule
(``rl.config``, ``rl.teachers``) does not load torch and SB3 through this package.
"""

from __future__ import annotations

import importlib

# public name -> the submodule that defines it
_HOMES = {
    "ALGOS": "config", "CONTROLS": "config", "TASKS": "config", "RLConfig": "config",
    "METRICS": "harness", "evaluate_episodes": "harness", "make_env": "harness",
    "make_vec": "harness", "train_and_evaluate": "harness", "train_seed": "harness",
    "plot_learning_curve": "plots",
}
__all__ = sorted(_HOMES)


def __getattr__(name: str):
    """``tactofind_policies.rl.NAME``: the name from its submodule, imported now."""
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
