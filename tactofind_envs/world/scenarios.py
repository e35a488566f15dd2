"""Scenarios: named overrides of the world settings' defaults. Explicit keywords override them.

Every default lives on its field in ``tactofind_envs.world.settings``; a scenario lists only
what it changes (``scenario_table()`` renders the table, docs/world_settings.md shows it).

``assumed-real`` (the default; ``"paper"`` is an alias kept for old code and records) is not the
paper's simulated world. The paper's simulator was PyBullet with 150 scanned and ShapeNet
meshes, and the paper states no sensing latency, stop deceleration, overtravel budget or gap
between objects. This is a MuJoCo world with generated objects, where the paper's protocol
(the arm stops on fingertip contact or the table only, K known, objects apart and movable)
meets our assumptions of a real robot: a camera-based tip reports touch 30 ms late, a stop
decelerates, guarded moves slow to bound the overshoot, objects stand at least 1 cm apart,
pair friction follows the object's. The table below says which setting is which.

``ideal`` is the suite's first world (exact 2 N guard, zero latency, 3 cm gaps, gel tips at
friction 1.0); it reproduces the earliest tables. ``clutter`` and ``hard`` go beyond the paper:
touching groups of objects in any resting pose, K unknown, then light objects and a fallible
sensor.

Every setting's source: "paper" (with the sentence of the TactoFind paper that states it) or
"assumed" (ours, with the reason). Rendered from the schema (``sources_table()``); the same
table is in docs/world_settings.md:

{sources_table}
"""

from __future__ import annotations

import math

DEFAULT_SCENARIO = "assumed-real"
# Names accepted for a scenario, and what they mean: "paper" was the default's name until the
# world was labelled for what it is (ours, with the paper's protocol); records and code use it.
SCENARIO_ALIASES = {"paper": DEFAULT_SCENARIO}

# m, mean 3-object center error of scripted localization under the default scenario, measured
# on development seeds 100..111 (train split): 1.6 cm. Identify-v1 and Grasp-v1 start from it.
MEASURED_LOCALIZATION_ERROR = 0.016

_CLUTTER = {"num_objects": 6, "min_gap": 0.0, "clustered": True, "poses": "any",
            "known_num_objects": False}

SCENARIOS = {
    DEFAULT_SCENARIO: {},
    "ideal": {"contact_latency": 0.0, "sensor_rate": None, "stop_deceleration": math.inf,
              "force_guard": 2.0,
              "force_guard_noise": 0.0, "min_gap": 0.03, "tip_friction": 1.0,
              "joint_encoder_noise": 0.0,
              "overtravel_budget": None,
              # 1 cm of Gaussian noise per axis: a mean distance of 1 cm x sqrt(pi/2)
              "candidate_start": "noise",
              "candidate_center_noise": 0.01 * math.sqrt(math.pi / 2)},
    "clutter": _CLUTTER,
    # 20-100 g objects diverge under implicitfast (a lying bottle spins up while it waits
    # outside the bin: 11 of 200 full-retrieval table scenes), so "hard" integrates Coriolis forces.
    "hard": {**_CLUTTER, "mass_range": (0.02, 0.1), "contact_miss_rate": 0.05,
             "false_contact_rate": 0.01, "tip_position_noise": 0.003, "integrator": "implicit",
             # joints about as uncertain as the tips: 0.02 rad per joint moves a fingertip
             # 2.8 mm per axis (sd, forward kinematics of the home pose)
             "joint_encoder_noise": 0.02},
}


class _Default:
    """The value of a keyword the user did not give: the scenario (then the default) decides."""

    def __repr__(self) -> str:
        return "DEFAULT"

    def __reduce__(self):
        return "DEFAULT"  # pickles as this module's singleton


DEFAULT = _Default()
