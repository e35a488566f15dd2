"""tactofind.bench.integrators: step rates per integrator from one state, divergent resets."""

from __future__ import annotations

import importlib


def test_step_rates_time_every_integrator_from_the_same_state():
    bench = importlib.reload(importlib.import_module("tactofind.bench.integrators"))
    bench.STEPS_PER_BLOCK = 50
    rates = bench.step_rates("TactoFind/Localize-v1", "paper", {"object_set": "primitives"}, 1)
    assert set(rates) == {"implicitfast", "implicit"} and min(rates.values()) > 0


def test_a_seed_that_diverged_under_implicitfast_resets_under_implicit():
    bench = importlib.reload(importlib.import_module("tactofind.bench.integrators"))
    bench.DIVERGED_SEEDS = bench.DIVERGED_SEEDS[:1]
    assert bench.diverged("implicit") == []
    assert bench.diverged("implicitfast") == list(bench.DIVERGED_SEEDS)
