"""WorldSettings: every setting of the simulated world, declared once.

Each setting is one dataclass field made by ``setting()``: its default (the default scenario's
value), its valid range or choices, its unit and a one-line doc. Validation is one loop over the
fields (``Spec.check``); scenarios (``tactofind_envs.world.scenarios``) only override defaults;
the documented tables (the base env's docstring, ``docs/world_settings.md``) are rendered from
the fields by ``settings_table()`` and ``scenario_table()``; ``as_config()`` is the read-only
mapping ``env.unwrapped.config`` shows. Adding a setting is adding one field here.

Every field also says where its default comes from (``Spec.source``): ``"paper"``, with the
sentence of the TactoFind paper that states it, or ``"assumed"``, ours, with the reason
(``Spec.basis``). ``sources_table()`` renders them; the scenario module's docstring and
docs/world_settings.md show the table. The paper's simulator was PyBullet with scanned and
ShapeNet meshes; this world is MuJoCo with generated objects, so even a "paper" value is the
paper's setting in our world, not its simulator.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from types import MappingProxyType

import numpy as np

from tactofind_envs import constants as C
from tactofind_envs.objects.catalog import SPLITS
from tactofind_envs.world import scenarios as _scenarios
from tactofind_envs.world.scenarios import (
    DEFAULT,
    DEFAULT_SCENARIO,
    MEASURED_LOCALIZATION_ERROR,
    SCENARIO_ALIASES,
    SCENARIOS,
)

MAX_NUM_OBJECTS = 8
# rad: kp 5 N m/rad x 0.5 rad = 2.5 N m at J1, about the stall torque of the hand's XH430 servos
MAX_GRASP_SQUEEZE = 0.5
MAX_DEBOUNCE = 5  # readings; 5 camera frames are 0.13 s of extra delay on every stop
POSES = ("stable", "any")
# Where Identify's and Grasp's candidate centers start (components/candidate_starts.py)
CANDIDATE_STARTS = ("localization", "noise")
JOINT_ENCODER_SIGMA = 2 * math.pi / 4096 / math.sqrt(12)  # rad, one count's rounding (4.4e-4)
# MuJoCo integrators a world may use. implicitfast drops the Coriolis derivatives: fast, but a
# light (< ~0.1 kg) object rolling on its side can spin up until the solver diverges; implicit
# keeps them, at 35-41 % fewer raw steps/s with island sleeping (benchmarks/results/integrators.md).
INTEGRATORS = ("implicitfast", "implicit")
# Where a setting's default comes from (Spec.source)
PAPER = "paper"  # stated in the TactoFind paper: Spec.basis quotes the sentence
ASSUMED = "assumed"  # ours: Spec.basis gives the reason
SOURCES = (PAPER, ASSUMED)
_ACCURATE_CONTACT = (
    'contact is exact: the paper sets "radial tapping with noisy contact detection rather '
    'than accurate binary contact direction (noisy contact)" as a baseline (Baselines and '
    'Evaluation Metrics); the models of noise, misses and false contacts are ours')
_STOP_RULE = (
    'the arm stops on contact or the table only: "To minimize object motion, as soon as any '
    'contact is encountered or if the tip of the gripper reaches the surface of the table, '
    'the arm\'s motion is stopped." (Object Localization with Tactile Sensing)')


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


def check_count(name: str, value, high: int, meaning: str = "") -> int:
    """``value`` as an int in 1..high (bools refused), or a ValueError naming the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= high:
        raise ValueError(f"{name}={value!r}; valid: an integer 1..{high}{meaning}")
    return int(value)


def _check_mass_range(name: str, mass_range):
    if len(mass_range) != 2:
        raise ValueError(f"{name}={mass_range!r}; valid: (low, high) in kg")
    low = check_range(f"{name}[0]", mass_range[0], 0.0)
    high = check_range(f"{name}[1]", mass_range[1], low)
    if low <= 0:
        raise ValueError(f"{name}={mass_range!r}: masses must be positive kg (0 < low <= high)")
    return (low, high)


@dataclass(frozen=True)
class Spec:
    """How one setting is checked and documented (see ``setting()``)."""

    doc: str
    unit: str = ""
    kind: str = "float"  # float, count, bool, choice, pair
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    optional: bool = False  # None is a valid value (its meaning is in ``doc``)
    positive: bool = False  # the low end is excluded
    aliases: tuple = ()  # (alias, choice) pairs: other names a choice accepts
    source: str = ""  # where the default comes from: PAPER or ASSUMED
    basis: str = ""  # PAPER: the paper's sentence that states it; ASSUMED: the reason

    def check(self, name: str, value):
        """The normalised value, or a ValueError naming ``name`` and what would be valid."""
        if value is None and self.optional:
            return None
        if self.kind == "bool":
            if not isinstance(value, (bool, np.bool_)):  # "false" would read as True
                raise ValueError(f"{name}={value!r} is not a bool (valid: True, False)")
            return bool(value)
        if self.kind == "choice":
            value = dict(self.aliases).get(value, value)
            if value not in self.choices:
                also = "".join(f", {a!r} for {c!r}" for a, c in self.aliases)
                raise ValueError(f"{name}={value!r} is not one of {self.choices}{also}")
            return value
        if self.kind == "count":
            return check_count(name, value, int(self.high))
        if self.kind == "pair":
            return _check_mass_range(name, value)
        value = check_range(name, value, self.low, self.high)
        if self.positive and value <= self.low:
            raise ValueError(f"{name}={value} must be above {self.low} "
                             f"(valid: {self.low} < {name} <= {self.high})")
        return value

    def valid(self) -> str:
        """The valid values, as the docs show them."""
        if self.kind == "bool":
            text = "True, False"
        elif self.kind == "choice":
            text = ", ".join(f'"{c}"' for c in self.choices)
            text += "".join(f' ("{a}": "{c}")' for a, c in self.aliases)
        elif self.kind == "count":
            text = f"integer 1..{self.high}"
        elif self.kind == "pair":
            text = "(low, high), 0 < low <= high"
        else:
            high = "inf" if self.high is None else f"{self.high:g}"
            text = f"{self.low:g} {'<' if self.positive else '<='} x <= {high}"
        return text + (", None" if self.optional else "")


def setting(default, doc: str, **spec):
    """A WorldSettings field: ``default`` (the default scenario's value) and its ``Spec``."""
    return field(default=default, metadata={"spec": Spec(doc, **spec)})


@dataclass(frozen=True)
class WorldSettings:
    """The world's settings: every field is a keyword of every task (docs/world_settings.md)."""

    scenario: str = setting(DEFAULT_SCENARIO, "a named set of defaults "
                            "(tactofind_envs.world.scenarios)", kind="choice",
                            choices=tuple(SCENARIOS), aliases=tuple(SCENARIO_ALIASES.items()),
        source=ASSUMED, basis="the paper has one simulated world (PyBullet, scanned and ShapeNet "
        "meshes); the scenarios are ours, the default our model of a real robot's world")
    num_objects: int = setting(3, "objects in the bin (the task's default; a ValueError when "
                               "they cannot fit)", kind="count", high=MAX_NUM_OBJECTS,
        source=PAPER, basis="\"We evaluated this for scenes with 3 objects.\" (Baselines and "
        "Evaluation Metrics; Identify-v1's 5: \"identifying the correct object out of 5 unique "
        "object instances that are randomly placed in the bin\")")
    object_split: str = setting("train", "split of the committed object set (val, test: novel)",
                                kind="choice", choices=SPLITS,
        source=ASSUMED, basis="the paper \"used the 150 object meshes collected in\" Chen et al. "
        "2022 (Google Scanned Objects, ShapeNet); ours are generated, split train/val/test; "
        "train, the encoder's training objects, is ours as the default, and a table names its split")
    friction: float = setting(0.5, "sliding friction of every contact pair that involves an "
                              "object (table, bin, hand and fingertips included)",
                              low=0.0, high=5.0, positive=True,
        source=PAPER, basis="Table VI varies \"the coefficient of friction (mu)\" over 0.5, 0.25 "
        "and 0.1, and its mu = 0.5 column holds the main results (91.3 %, 69.8 %); in PyBullet, "
        "where pairs combine otherwise")
    mass_range: tuple[float, float] | None = setting(
        None, "each object's mass drawn uniformly per episode, inertia scaled with it; None keeps "
        "the set's masses", unit="kg", kind="pair", optional=True,
        source=ASSUMED, basis="the paper varies mass (\"as we change object friction and "
        "mass\") but states no masses; ours are the generated objects'")
    sensor_noise: float = setting(0.0, "sigma of Gaussian noise on the touch force; detection "
                                  "then needs 0.02 N + 4 sigma", unit="N", low=0.0, high=10.0,
        source=PAPER, basis=_ACCURATE_CONTACT)
    static_objects: bool = setting(False, "objects fixed in place (the paper's static-object "
                                   "ablation)", kind="bool",
        source=PAPER, basis="\"All objects are rigid and movable, and the agent has no prior "
        "knowledge of distractor object shapes.\" (Problem Setup)")
    frame_skip: int = setting(20, "physics substeps (2.5 ms) per joint-control step",
                              kind="count", high=C.MAX_FRAME_SKIP,
        source=ASSUMED, basis="joint control is ours (the paper has no joint-level agent): 20 "
        "substeps, a 20 Hz control rate")
    sensor_rate: float | None = setting(
        30.0, "camera frames per second of the fingertip sensor: one reading per frame, held "
        "until the next; None: a reading every physics substep (an ideal sensor)", unit="Hz",
        low=1.0, high=400.0, optional=True,
        source=ASSUMED, basis="the tip is a camera (\"The deformations are recorded as a RGB "
        "image by the camera.\"); the paper states no frame rate, 30 Hz is ours")
    contact_latency: float = setting(0.03, "from a camera frame to the robot receiving its "
                                     "reading; the arm keeps moving meanwhile", unit="s",
                                     low=0.0, high=0.1,
        source=ASSUMED, basis="the paper states no latency; the tip is a camera whose "
        "images a model classifies, so one 30 Hz frame (33 ms) of delay is ours")
    stop_deceleration: float = setting(2.0, "deceleration of a guarded move once its stop is "
                                       "known (inf: instant)", unit="m/s^2", low=0.1, high=None,
        source=ASSUMED, basis="the paper stops the arm \"as soon as any contact is "
        "encountered\" and states no deceleration; 2 m/s^2 for a stopping arm is ours")
    force_guard: float | None = setting(
        None, "protective stop on a noisy wrist-load estimate; None: stop on fingertip contact "
        "or the table only (the paper's rule). Its stops never mark cells occupied", unit="N",
        low=0.1, high=100.0, optional=True,
        source=PAPER, basis=_STOP_RULE)
    force_guard_noise: float = setting(1.0, "sigma of the wrist-load estimate per reading",
                                       unit="N", low=0.0, high=10.0,
        source=ASSUMED, basis="used only with force_guard, which the paper has not; the "
        "noise of a wrist-load estimate is ours")
    deflection_guard: float | None = setting(
        None, "a guarded descent also stops when a finger joint reading (as late as a touch) "
        "leaves its start value by more than this; None: the paper's rule. Its stops never "
        "mark cells occupied", unit="rad", low=0.005, high=1.0, optional=True,
        source=PAPER, basis=_STOP_RULE)
    grasp_squeeze: float | None = setting(
        None, "a caging grasp squeezes every J1 exactly this far past first contact; None: the "
        "adaptive squeeze (+0.12..0.24 rad until every tip reports contact area). The twin "
        "ignores it", unit="rad", low=0.05, high=MAX_GRASP_SQUEEZE, optional=True,
        source=PAPER, basis="\"After all three fingers touch the object with a sufficient "
        "amount of contact, we lift the arm to grasp the object.\" (Grasping); the squeeze "
        "steps (+0.12..0.24 rad) are ours")
    contact_miss_rate: float = setting(0.0, "chance per reading (camera frame, per tip) that a "
                                       "real contact goes unreported", low=0.0, high=1.0,
        source=PAPER, basis=_ACCURATE_CONTACT)
    false_contact_rate: float = setting(0.0, "chance per reading that a contact is reported "
                                        "that is not there", low=0.0, high=1.0,
        source=PAPER, basis=_ACCURATE_CONTACT)
    contact_debounce: int = setting(1, "readings a tip's contact must hold without a break "
                                    "before a guarded move stops on it (1: the first)",
                                    unit="readings", kind="count", high=MAX_DEBOUNCE,
        source=PAPER, basis="\"when touch happens on any of the fingertips (c^t_j = 1), we "
        "record the fingertip position p_j^t and stop moving the finger\" (Dynamic Object "
        "Identification): the first reading stops it")
    tip_position_noise: float = setting(0.0, "sigma per axis of reported fingertip positions",
                                        unit="m", low=0.0, high=0.02,
        source=ASSUMED, basis="the robot \"observes fingertip positions ... estimated "
        "through joint encoders\"; the paper states no error for them, so none is ours")
    joint_encoder_noise: float = setting(
        JOINT_ENCODER_SIGMA, "sigma of each revolute joint reading (mount yaw, nine finger "
        "joints) in the joints observation; the mount's linear axes read exactly", unit="rad",
        low=0.0, high=0.1,
        source=ASSUMED, basis="the paper states no encoder error; ours: the D'Claw's Dynamixel "
        "servos read 4,096 counts a turn, and a count's rounding is uniform, sd "
        "2 pi / 4096 / sqrt(12) = 4.4e-4 rad (so joint readings are not exact where tip "
        "positions are noisy)")
    tip_friction: float | None = setting(
        None, "friction of the fingertip gel; None: tip-object pairs follow friction (a pair "
        "takes the larger of the two)", low=0.01, high=5.0, optional=True,
        source=ASSUMED, basis="the paper states one coefficient of friction and none for the "
        "gel; tip-object pairs following the object's is ours")
    min_gap: float = setting(0.01, "between objects' footprint circles (0: objects may touch)",
                             unit="m", low=0.0, high=0.1,
        source=ASSUMED, basis="the paper assumes \"that objects do not touch each other\" but "
        "states no gap; 1 cm is ours")
    clustered: bool = setting(False, "objects placed in touching groups", kind="bool",
        source=PAPER, basis="\"Assuming that no two objects are vertically stacked and that "
        "objects do not touch each other, our approach to object localization consists of two "
        "steps\" (Object Localization with Tactile Sensing)")
    poses: str = setting("stable", "stable: compact resting poses; any: every resting pose",
                         kind="choice", choices=POSES,
        source=ASSUMED, basis="the paper places objects \"in random poses in a bin\" and says no "
        "more; compact stable resting poses are ours")
    known_num_objects: bool = setting(True, "K is given (observation num_objects); False hides "
                                      "it (the answer then names K)", kind="bool",
        source=PAPER, basis="\"The occupancy map is clustered using K-means algorithm, "
        "with a known value of K corresponding to the number of objects in the bin.\" (Object "
        "Localization with Tactile Sensing)")
    candidate_start: str = setting(
        "localization", "where Identify's and Grasp's candidate centers start: localization: "
        "each true center plus an error vector drawn from the scripted localization's measured "
        "errors for that object count, outliers included; noise: Gaussian noise of mean "
        "distance candidate_center_noise", kind="choice", choices=CANDIDATE_STARTS,
        source=ASSUMED, basis="the paper identifies after its localization, so identification "
        "starts from that localization's centers; drawing its measured errors "
        "(benchmarks/results/localization_errors.md, development seeds) is ours")
    candidate_center_noise: float = setting(
        MEASURED_LOCALIZATION_ERROR, "with candidate_start noise: mean distance of Identify's "
        "and Grasp's starting centers from the truth", unit="m",
        low=0.0, high=0.05,
        source=ASSUMED, basis="the paper does not say where identification starts; "
        "ours: the mean error of our 3-object localization on 12 development scenes (Table I's "
        "is 3.6 cm)")
    overtravel_budget: float | None = setting(
        0.002, "guarded moves slow down so that a late stop travels at most this far past "
        "contact; None: nominal speeds", unit="m", low=0.0001, high=0.05, optional=True,
        source=ASSUMED, basis="the paper states no speeds; a late stop (latency, "
        "deceleration) overshooting at most 2 mm is ours")
    integrator: str = setting("implicitfast", "MuJoCo integrator; implicit integrates Coriolis "
                              "forces (light objects), 35-41 % fewer raw steps/s", kind="choice",
                              choices=INTEGRATORS,
        source=ASSUMED, basis="\"We built the simulation environment in PyBullet.\" (Experiments); "
        "a MuJoCo integrator is ours")
    island_sleep: bool = setting(
        True, "MuJoCo island sleeping: objects at rest stop being simulated until something "
        "touches them or they are moved (sleep tolerance 1 mm/s); a speed lever; never on with "
        "static_objects (nothing to sleep; MuJoCo would not place the welded objects)",
        kind="bool",
        source=ASSUMED, basis="a MuJoCo speed lever, ours (the scripted results of 30 "
        "development scenes per task agree with every body awake)")
    fast_forward: bool = setting(
        True, "free-air fast-forward: a hand cruising through empty air (transients gone, "
        "every object asleep, a 2 mm margin to every surface) jumps ahead in closed form instead "
        "of stepping, every camera frame still taken; False steps every substep (the reference)",
        kind="bool",
        source=ASSUMED, basis="a speed lever, ours: stepping and jumping agree on the hand "
        "state at first contact to 1e-9 m (tests/test_free_air.py); paired scripted episodes "
        "in benchmarks/results/agreement_fast_forward.md")

    def __post_init__(self):
        for f in fields(self):  # normalise the validated values of a frozen dataclass
            object.__setattr__(self, f.name, f.metadata["spec"].check(f.name, getattr(self, f.name)))

    @classmethod
    def keywords(cls) -> tuple[str, ...]:
        """Every setting's name: the world keywords every task accepts."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_keywords(cls, scenario: str, explicit: dict, task_defaults: dict) -> WorldSettings:
        """Settings from the field defaults, overridden by the task's defaults, the scenario's
        overrides and the explicit keywords, in that order. ``explicit`` may hold DEFAULT for
        keywords left out."""
        spec = {f.name: f.metadata["spec"] for f in fields(cls)}
        scenario = spec["scenario"].check("scenario", scenario)
        values = {**task_defaults, **SCENARIOS[scenario]}
        values.update({k: v for k, v in explicit.items() if v is not DEFAULT})
        values["scenario"] = scenario
        if (explicit.get("candidate_center_noise", DEFAULT) is not DEFAULT
                and values.get("candidate_start", "localization") != "noise"):
            raise ValueError("candidate_center_noise sets the Gaussian start, which only "
                             "candidate_start='noise' uses; pass candidate_start='noise' too "
                             f"(candidate_start is {values.get('candidate_start', 'localization')!r})")
        return cls(**values)

    def as_config(self, **extra) -> MappingProxyType:
        """Read-only mapping of every setting (plus ``extra``, e.g. the object set's name)."""
        return MappingProxyType({**asdict(self), **extra})


def tip_object_friction(friction: float, tip_friction: float | None) -> float:
    """Sliding friction of a tip-object contact: the object's ``friction`` unless the tips
    have their own ``tip_friction``, then the larger of the two (MuJoCo's pairing)."""
    return float(friction) if tip_friction is None else max(float(tip_friction), float(friction))


def _show(value) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}"
    return str(value)


def _field_table(cls, head: tuple, cells) -> str:
    """A markdown table with a row per field: its name, its default, then ``cells(spec)``."""
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for f in fields(cls):
        row = (f.name, _show(f.default), *cells(f.metadata["spec"]))
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


def settings_table(cls=WorldSettings) -> str:
    """The markdown table of every setting: name, default, valid values, unit, meaning."""
    return _field_table(cls, ("name", "default", "valid", "unit", "meaning"),
                        lambda spec: (spec.valid(), spec.unit or "-", spec.doc))


def scenario_table(cls=WorldSettings) -> str:
    """The markdown table of what each scenario overrides (blank: the default's value), with
    each setting's unit (every value of a row is in it)."""
    names = [n for n in SCENARIOS if n != DEFAULT_SCENARIO]
    rows = ["| setting | unit | default | " + " | ".join(names) + " |",
            "|---|---|---|" + "---|" * len(names)]
    for f in fields(cls):
        if any(f.name in SCENARIOS[n] for n in names):
            unit = f.metadata["spec"].unit or "-"
            cells = [_show(SCENARIOS[n][f.name]) if f.name in SCENARIOS[n] else "" for n in names]
            rows.append(f"| {f.name} | {unit} | {_show(f.default)} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def sources_table(cls=WorldSettings) -> str:
    """The markdown table of where every setting's default comes from: name, default, source
    ("paper" or "assumed") and the paper's sentence or our reason."""
    return _field_table(cls, ("name", "default", "source", "the paper's words, or our reason"),
                        lambda spec: (spec.source or "-", spec.basis or "-"))


def render_tables(doc: str, **tables: str) -> str:
    """``doc`` with each ``{name}`` placeholder replaced by ``tables[name]``, each table
    indented as its placeholder's line (Python 3.13 dedents docstrings itself)."""
    for name, table in tables.items():
        at = doc.index("{" + name + "}")
        indent = doc[doc.rindex("\n", 0, at) + 1:at]
        doc = doc.replace("{" + name + "}", table.replace("\n", "\n" + indent))
    return doc


def settings_page(cls=WorldSettings) -> str:
    """docs/world_settings.md: both tables, as ``python -m tactofind_envs.world.settings`` prints."""
    return "\n".join([
        "# World settings",
        "",
        "<!-- generated by `python -m tactofind_envs.world.settings > docs/world_settings.md`;"
        " tests/test_settings_schema.py fails when it and the schema disagree -->",
        "",
        "Every setting is a keyword of every task (`gym.make(task_id, friction=0.8)`), validated"
        " on construction and shown in `env.unwrapped.config`. A setting left out takes the"
        " scenario's value, else the task's default (`num_objects`), else the default below.",
        "",
        settings_table(cls),
        "",
        "## Scenarios",
        "",
        "`scenario=` picks a named set of overrides; blank cells keep the default"
        f' ("{DEFAULT_SCENARIO}", the default scenario, overrides nothing).',
        "",
        scenario_table(cls),
        "",
        "## Sources",
        "",
        "The paper's simulator was PyBullet with 150 scanned and ShapeNet meshes; this world is"
        " MuJoCo with generated objects. Each default is the paper's (its sentence quoted) or"
        " assumed by us (the reason given); the paper states none of the latency, deceleration,"
        " overtravel budget or gap.",
        "",
        sources_table(cls),
        "",
    ])


_scenarios.__doc__ = render_tables(_scenarios.__doc__, sources_table=sources_table())


if __name__ == "__main__":
    print(settings_page(), end="")
