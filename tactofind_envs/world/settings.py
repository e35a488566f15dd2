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


@dataclass(frozen=True)
class WorldSettings:
    """The world's settings (see TactoFindEnv's keyword table for their meaning)."""

    num_objects: int = 3
    object_split: str = "train"
    friction: float = 0.5
    mass_range: tuple[float, float] | None = None
    sensor_noise: float = 0.0
    static_objects: bool = False
    frame_skip: int = 20

    def __post_init__(self):
        n = self.num_objects
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_NUM_OBJECTS:
            raise ValueError(f"num_objects={n!r}; valid: an integer 1..{MAX_NUM_OBJECTS}")
        friction = check_range("friction", self.friction, 0.0, 5.0)
        if friction <= 0:
            raise ValueError(f"friction={self.friction} must be positive (valid: 0 < friction <= 5)")
        skip = self.frame_skip
        if not isinstance(skip, (int, np.integer)) or not 1 <= skip <= C.TOUCH_HISTORY:
            raise ValueError(f"frame_skip={skip!r}; valid: an integer 1..{C.TOUCH_HISTORY}")
        set_field = object.__setattr__  # normalise the validated values of a frozen dataclass
        set_field(self, "num_objects", int(n))
        set_field(self, "friction", friction)
        set_field(self, "mass_range", _check_mass_range(self.mass_range))
        set_field(self, "sensor_noise", check_range("sensor_noise", self.sensor_noise, 0.0, 10.0))
        set_field(self, "static_objects", bool(self.static_objects))
        set_field(self, "frame_skip", int(skip))

    def as_config(self, **extra) -> MappingProxyType:
        """Read-only mapping of every setting (plus ``extra``, e.g. the object set's name)."""
        return MappingProxyType({**asdict(self), **extra})
