"""Scenarios: named sets of world defaults. Explicit keywords override a scenario's values.

| setting | paper (default) | ideal | clutter | hard |
|---|---|---|---|---|
| contact_latency (s) | 0.03 | 0 | 0.03 | 0.03 |
| stop_deceleration (m/s^2) | 2.0 | inf (instant) | 2.0 | 2.0 |
| force_guard (N) | None | 2.0 | None | None |
| force_guard_noise (N) | 1.0 | 0 (exact constraint force) | 1.0 | 1.0 |
| deflection_guard (rad) | None | None | None | None |
| grasp_squeeze (rad) | None (adaptive) | None | None | None |
| contact_miss_rate | 0 | 0 | 0 | 0.05 |
| false_contact_rate | 0 | 0 | 0 | 0.01 |
| contact_debounce (readings) | 1 | 1 | 1 | 1 |
| tip_position_noise (m) | 0 | 0 | 0 | 0.003 |
| tip_friction | None (= friction) | 1.0 | None | None |
| min_gap (m) | 0.01 | 0.03 | 0 | 0 |
| clustered | False | False | True | True |
| poses | "stable" | "stable" | "any" | "any" |
| known_num_objects | True | True | False | False |
| num_objects | task's | task's | 6 | 6 |
| mass_range (kg) | None | None | None | (0.02, 0.1) |
| overtravel_budget (m) | 0.002 | None (nominal speeds) | 0.002 | 0.002 |
| candidate_center_noise (m) | measured paper error | 1.25 (1 cm per axis) | as paper | as paper |
| integrator | "implicitfast" | "implicitfast" | "implicitfast" | "implicit" (light objects) |

``paper`` is the TactoFind paper's simulated world: the arm stops on fingertip contact or the
table only, a camera-based tip reports touch 30 ms late, pair friction follows the object's.
``ideal`` is the suite's world before release 0.2 (exact 2 N guard, zero latency, 3 cm gaps,
gel tips at friction 1.0); it reproduces the earlier tables. ``clutter`` and ``hard`` go beyond
the paper: touching groups of objects in any resting pose, K unknown, then light objects and a
fallible sensor.
"""

from __future__ import annotations

import math

# m, mean 3-object center error of scripted localization under "paper", measured on
# development seeds 100..111 (train split): 1.6 cm. Identify-v0 and Grasp-v0 start from it.
PAPER_LOCALIZATION_ERROR = 0.016

PAPER = {
    "object_split": "train",
    "friction": 0.5,
    "sensor_noise": 0.0,
    "static_objects": False,
    "frame_skip": 20,
    "contact_latency": 0.03,
    "stop_deceleration": 2.0,
    "force_guard": None,
    "force_guard_noise": 1.0,
    "deflection_guard": None,
    "grasp_squeeze": None,
    "contact_miss_rate": 0.0,
    "false_contact_rate": 0.0,
    "contact_debounce": 1,
    "tip_position_noise": 0.0,
    "tip_friction": None,
    "min_gap": 0.01,
    "clustered": False,
    "poses": "stable",
    "known_num_objects": True,
    "mass_range": None,
    # Guarded moves slow down so that a late stop travels at most this far past contact (m).
    "overtravel_budget": 0.002,
    # Identify-v0 and Grasp-v0 start from noisy centers whose mean distance from the truth is
    # this (m): the paper world's measured 3-object localization error
    # (benchmarks/results/localization.md, scripted, scenario "paper").
    "candidate_center_noise": PAPER_LOCALIZATION_ERROR,
    "integrator": "implicitfast",
}

_CLUTTER = {"num_objects": 6, "min_gap": 0.0, "clustered": True, "poses": "any",
            "known_num_objects": False}

SCENARIOS = {
    "paper": {},
    "ideal": {"contact_latency": 0.0, "stop_deceleration": math.inf, "force_guard": 2.0,
              "force_guard_noise": 0.0, "min_gap": 0.03, "tip_friction": 1.0,
              "overtravel_budget": None,
              # 1 cm of Gaussian noise per axis, as release 0.1 had: mean distance 1 cm x sqrt(pi/2)
              "candidate_center_noise": 0.01 * math.sqrt(math.pi / 2)},
    "clutter": _CLUTTER,
    # 20-100 g objects diverge under implicitfast (a lying bottle spins up while it waits
    # outside the bin: 11 of 200 Table VI scenes), so "hard" integrates Coriolis forces.
    "hard": {**_CLUTTER, "mass_range": (0.02, 0.1), "contact_miss_rate": 0.05,
             "false_contact_rate": 0.01, "tip_position_noise": 0.003, "integrator": "implicit"},
}


class _Default:
    """The value of a keyword the user did not give: the scenario (then the paper) decides."""

    def __repr__(self) -> str:
        return "DEFAULT"

    def __reduce__(self):
        return "DEFAULT"  # pickles as this module's singleton


DEFAULT = _Default()


def resolve(scenario: str, explicit: dict, task_defaults: dict) -> dict:
    """Every world setting: explicit keywords, else the scenario's, else the task's, else the
    paper's. ``explicit`` may hold DEFAULT for keywords left out."""
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario={scenario!r} is not one of {tuple(SCENARIOS)}")
    values = {**PAPER, **task_defaults, **SCENARIOS[scenario]}
    values.update({k: v for k, v in explicit.items() if v is not DEFAULT})
    return values
