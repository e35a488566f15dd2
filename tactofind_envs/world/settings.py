"""WorldSettings: every setting of the simulated world, validated once, shown as ``config``.

The env's keywords that describe the world (not the task) land here. Each is checked with an
error that names the keyword and its valid range; ``as_config()`` is the read-only mapping
``env.unwrapped.config`` shows.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from types import MappingProxyType

import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.world.scenarios import resolve

MAX_NUM_OBJECTS = 8


def check_range(name: str, value, low: float, high: float | None = None) -> float:
    """``value`` as a float, or a ValueError naming the parameter and its valid range."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    upper = math.inf if high is None else high
    if not (low <= value <= upper) or math.isnan(value):
        raise ValueError(f"{name}={value} is out of range; valid: {low} <= {name} <= {upper}")
    return value


def _check_mass_range(mass_range):
    if mass_range is None:
        return None
    if len(mass_range) != 2:
        raise ValueError(f"mass_range={mass_range!r}; valid: (low, high) in kg")
    low = check_range("mass_range[0]", mass_range[0], 0.0)
    high = check_range("mass_range[1]", mass_range[1], low)
    if low <= 0:
        raise ValueError(f"mass_range={mass_range!r}: masses must be positive kg (0 < low <= high)")
    return (low, high)


POSES = ("stable", "any")
# MuJoCo integrators a world may use. implicitfast drops the Coriolis derivatives: fast, but a
# light (< ~0.1 kg) object rolling on its side can spin up until the solver diverges; implicit
# keeps them, at 15-30 % fewer steps/s
# (benchmarks/results/integrators.md).
INTEGRATORS = ("implicitfast", "implicit")


def tip_object_friction(friction: float, tip_friction: float | None) -> float:
    """Sliding friction of a tip-object contact: the object's ``friction`` unless the tips
    have their own ``tip_friction``, then the larger of the two (MuJoCo's pairing)."""
    return float(friction) if tip_friction is None else max(float(tip_friction), float(friction))


def _check_optional(name: str, value, low: float, high: float | None = None):
    return None if value is None else check_range(name, value, low, high)


def _check_rate(name: str, value) -> float:
    return check_range(name, value, 0.0, 1.0)


# rad: kp 5 N m/rad x 0.5 rad = 2.5 N m at J1, about the stall torque of the hand's XH430 servos
MAX_GRASP_SQUEEZE = 0.5
MAX_DEBOUNCE = 5  # readings; 5 camera frames are 0.13 s of extra delay on every stop


def check_count(name: str, value, high: int, meaning: str = "") -> int:
    """``value`` as an int in 1..high (bools refused), or a ValueError naming the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= high:
        raise ValueError(f"{name}={value!r}; valid: an integer 1..{high}{meaning}")
    return int(value)


@dataclass(frozen=True)
class WorldSettings:
    """The world's settings (see TactoFindEnv's keyword table and world/scenarios.py)."""

    num_objects: int = 3
    object_split: str = "train"
    friction: float = 0.5
    mass_range: tuple[float, float] | None = None
    sensor_noise: float = 0.0
    static_objects: bool = False
    frame_skip: int = 20
    scenario: str = "paper"
    contact_latency: float = 0.03
    stop_deceleration: float = 2.0
    force_guard: float | None = None
    force_guard_noise: float = 1.0
    deflection_guard: float | None = None
    grasp_squeeze: float | None = None
    contact_miss_rate: float = 0.0
    false_contact_rate: float = 0.0
    contact_debounce: int = 1
    tip_position_noise: float = 0.0
    tip_friction: float | None = None
    min_gap: float = 0.01
    clustered: bool = False
    poses: str = "stable"
    known_num_objects: bool = True
    candidate_center_noise: float = 0.016
    overtravel_budget: float | None = 0.002
    integrator: str = "implicitfast"

    def __post_init__(self):
        n = check_count("num_objects", self.num_objects, MAX_NUM_OBJECTS)
        friction = check_range("friction", self.friction, 0.0, 5.0)
        if friction <= 0:
            raise ValueError(f"friction={self.friction} must be positive (valid: 0 < friction <= 5)")
        skip = self.frame_skip
        if not isinstance(skip, (int, np.integer)) or not 1 <= skip <= C.TOUCH_HISTORY:
            raise ValueError(f"frame_skip={skip!r}; valid: an integer 1..{C.TOUCH_HISTORY}")
        set_field = object.__setattr__  # normalise the validated values of a frozen dataclass
        set_field(self, "num_objects", n)
        set_field(self, "friction", friction)
        set_field(self, "mass_range", _check_mass_range(self.mass_range))
        set_field(self, "sensor_noise", check_range("sensor_noise", self.sensor_noise, 0.0, 10.0))
        set_field(self, "static_objects", bool(self.static_objects))
        set_field(self, "frame_skip", int(skip))
        set_field(self, "contact_latency", check_range("contact_latency", self.contact_latency, 0.0, 0.1))
        set_field(self, "stop_deceleration",
                  check_range("stop_deceleration", self.stop_deceleration, 0.1, math.inf))
        set_field(self, "force_guard", _check_optional("force_guard", self.force_guard, 0.1, 100.0))
        set_field(self, "force_guard_noise",
                  check_range("force_guard_noise", self.force_guard_noise, 0.0, 10.0))
        set_field(self, "deflection_guard",
                  _check_optional("deflection_guard", self.deflection_guard, 0.005, 1.0))
        set_field(self, "grasp_squeeze",
                  _check_optional("grasp_squeeze", self.grasp_squeeze, 0.05, MAX_GRASP_SQUEEZE))
        set_field(self, "contact_miss_rate", _check_rate("contact_miss_rate", self.contact_miss_rate))
        set_field(self, "false_contact_rate", _check_rate("false_contact_rate", self.false_contact_rate))
        set_field(self, "contact_debounce", check_count(
            "contact_debounce", self.contact_debounce, MAX_DEBOUNCE,
            " (consecutive readings a contact must hold before a move stops on it)"))
        set_field(self, "tip_position_noise",
                  check_range("tip_position_noise", self.tip_position_noise, 0.0, 0.02))
        set_field(self, "tip_friction", _check_optional("tip_friction", self.tip_friction, 0.01, 5.0))
        set_field(self, "min_gap", check_range("min_gap", self.min_gap, 0.0, 0.1))
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator={self.integrator!r} is not one of {INTEGRATORS}")
        if self.poses not in POSES:
            raise ValueError(f"poses={self.poses!r} is not one of {POSES}")
        set_field(self, "clustered", bool(self.clustered))
        set_field(self, "known_num_objects", bool(self.known_num_objects))
        set_field(self, "overtravel_budget",
                  _check_optional("overtravel_budget", self.overtravel_budget, 0.0001, 0.05))
        set_field(self, "candidate_center_noise",
                  check_range("candidate_center_noise", self.candidate_center_noise, 0.0, 0.05))

    @classmethod
    def from_keywords(cls, scenario: str, explicit: dict, task_defaults: dict) -> WorldSettings:
        """Settings from a scenario's defaults overridden by the explicit keywords."""
        values = resolve(scenario, explicit, task_defaults)
        return cls(scenario=scenario, **{k: values[k] for k in cls.__dataclass_fields__ if k != "scenario"})

    def as_config(self, **extra) -> MappingProxyType:
        """Read-only mapping of every setting (plus ``extra``, e.g. the object set's name)."""
        return MappingProxyType({**asdict(self), **extra})
