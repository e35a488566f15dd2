"""Scenarios: named overrides of the world settings' defaults. Explicit keywords override them.

Every default lives on its field in ``tactofind_envs.world.settings``; a scenario lists only
what it changes (``scenario_table()`` renders the table, docs/world_settings.md shows it).

``paper`` (the default) is the suite's model of the paper's simulated world: the arm stops on
fingertip contact or the table only, a camera-based tip reports touch 30 ms late, pair friction
follows the object's. ``ideal`` is the suite's first world (exact 2 N guard, zero latency, 3 cm
gaps, gel tips at friction 1.0); it reproduces the earliest tables. ``clutter`` and ``hard`` go
beyond the paper: touching groups of objects in any resting pose, K unknown, then light objects
and a fallible sensor.
"""

from __future__ import annotations

import math

# m, mean 3-object center error of scripted localization under "paper", measured on
# development seeds 100..111 (train split): 1.6 cm. Identify-v0 and Grasp-v0 start from it.
PAPER_LOCALIZATION_ERROR = 0.016

_CLUTTER = {"num_objects": 6, "min_gap": 0.0, "clustered": True, "poses": "any",
            "known_num_objects": False}

SCENARIOS = {
    "paper": {},
    "ideal": {"contact_latency": 0.0, "stop_deceleration": math.inf, "force_guard": 2.0,
              "force_guard_noise": 0.0, "min_gap": 0.03, "tip_friction": 1.0,
              "overtravel_budget": None,
              # 1 cm of Gaussian noise per axis: a mean distance of 1 cm x sqrt(pi/2)
              "candidate_center_noise": 0.01 * math.sqrt(math.pi / 2)},
    "clutter": _CLUTTER,
    # 20-100 g objects diverge under implicitfast (a lying bottle spins up while it waits
    # outside the bin: 11 of 200 Table VI scenes), so "hard" integrates Coriolis forces.
    "hard": {**_CLUTTER, "mass_range": (0.02, 0.1), "contact_miss_rate": 0.05,
             "false_contact_rate": 0.01, "tip_position_noise": 0.003, "integrator": "implicit"},
}


class _Default:
    """The value of a keyword the user did not give: the scenario (then the default) decides."""

    def __repr__(self) -> str:
        return "DEFAULT"

    def __reduce__(self):
        return "DEFAULT"  # pickles as this module's singleton


DEFAULT = _Default()
