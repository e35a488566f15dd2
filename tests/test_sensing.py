"""The paper's world: late, fallible touch; decelerating stops; the force guard; pair friction;
touching scenes; hidden K; and a scripted episode of every task in every scenario."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import PRESS_BOX, Rig

import tactofind_envs
from tactofind_envs import constants as C
from tactofind_envs.components import OccupancyMap, ProbeGrid
from tactofind_envs.world import scene
from tactofind_envs.world import sensing as sensing_model
from tactofind_envs.world.base import ProbeResult
from tactofind_envs.world.scenarios import SCENARIOS
from tactofind_envs.world.sensing import SensingModel
from tactofind_envs.world.settings import WorldSettings
from tactofind_policies import scripted_policy
from tactofind_policies.base import run_episode

FAST = dict(object_set="primitives")


def _overtravel(latency: float, decel: float, speed: float = 0.1, debounce: int = 1,
               sensor_rate: float | None = None) -> float:
    """Setpoint travel from the first real touch to rest, descending onto a fixed box (an
    every-substep sensor unless ``sensor_rate`` is given)."""
    rig = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], scenario="paper",
              contact_latency=latency, stop_deceleration=decel, overtravel_budget=None,
              contact_debounce=debounce, sensor_rate=sensor_rate)
    first = {}

    def watch():
        if "z" not in first and rig.contacts(rig.data).any():
            first["z"] = rig.controller.mount_setpoint[2]

    rig.controller.on_substep = watch
    result = rig.controller.descend(speed=speed)
    assert result.stopped_on_contact and result.contact.any()
    return first["z"] - rig.controller.mount_setpoint[2]


@pytest.mark.parametrize("latency,decel", [(0.03, 2.0), (0.05, 4.0), (0.0, 2.0)])
def test_latency_delays_the_stop_as_set(latency, decel):
    v = 0.1
    expected = v * latency + v * v / (2 * decel)
    assert _overtravel(latency, decel, v) == pytest.approx(expected, abs=5e-4)


def test_camera_frames_delay_the_stop_by_up_to_one_frame():
    """At 30 Hz a touch waits for the next frame: the stop comes between the latency and the
    latency plus one frame after it."""
    v, latency, decel, frame = 0.1, 0.03, 2.0, 1 / 30.0
    got = _overtravel(latency, decel, v, sensor_rate=30.0)
    brake = v * v / (2 * decel)
    assert v * latency + brake - 5e-4 <= got <= v * (latency + frame) + brake + 5e-4


def test_debounce_delays_the_stop_by_whole_frames():
    v, latency, decel, debounce, rate = 0.1, 0.03, 2.0, 2, 30.0
    brake = v * v / (2 * decel)
    got = _overtravel(latency, decel, v, debounce, sensor_rate=rate)
    # the first report waits up to a frame, the debounce adds one whole frame
    low = v * (latency + (debounce - 1) / rate) + brake
    assert low - 5e-4 <= got <= low + v / rate + 5e-4


def test_guarded_speed_cap_counts_the_debounce():
    fast = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], scenario="paper")
    slow = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], scenario="paper",
               contact_debounce=3)
    v = slow.controller.stop.capped(0.15)
    assert v < fast.controller.stop.capped(0.15)
    delay = slow.settings.contact_latency + 3 / 30.0  # the wait for a frame, then two more
    assert v * delay + v * v / (2 * slow.settings.stop_deceleration) == pytest.approx(
        slow.settings.overtravel_budget)


def test_instant_stop_without_latency_holds_where_it_touched():
    assert abs(_overtravel(0.0, float("inf"))) < 3e-4


def test_overtravel_budget_caps_guarded_speeds():
    settings = WorldSettings.from_keywords("paper", {}, {"num_objects": 1})
    rig = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], scenario="paper")
    v = rig.controller.stop.capped(0.15)
    assert v < 0.15
    worst = settings.contact_latency + 1 / settings.sensor_rate  # latency and a frame's wait
    assert v * worst + v * v / (2 * settings.stop_deceleration) == pytest.approx(
        settings.overtravel_budget)


def _palm_on_box(force_guard):
    """Open fingers over a thin, tall fixed box: the palm, not a fingertip, meets it."""
    small = PRESS_BOX.__class__("tall_box", "box", (0.015, 0.015, 0.12))  # 24 cm: the palm meets it
    rig = Rig([small], static=True, positions=[(0.0, 0.0)], fingers=C.OPEN_FINGER_POSE,
              scenario="paper", force_guard=force_guard, force_guard_noise=0.0)
    return rig.controller.descend(speed=0.05)


def test_no_force_guard_never_stops_on_load():
    result = _palm_on_box(None)
    assert not result.contact.any() and not result.force_stop and not result.stopped_on_contact


def test_force_guard_stops_on_load_and_reports_no_touch():
    result = _palm_on_box(2.0)
    assert result.force_stop and not result.contact.any()


def _descent_beside_tall_box(deflection_guard):
    """A probe descends beside a free 10 cm box: the tips pass it, finger 1's servo boxes land
    on its top. Returns the descent's result and how far the box moved (m)."""
    tall = PRESS_BOX.__class__("tall_box", "box", (0.02, 0.02, 0.05), density=300)
    rig = Rig([tall], static=False, positions=[(0.03, 0.06)], scenario="paper",
              deflection_guard=deflection_guard)
    rig.controller.hold(0.3)
    start = scene.object_positions(rig.scene, rig.data)[0, :2].copy()
    result = rig.controller.descend()
    rig.controller.hold(0.3)
    return result, float(np.linalg.norm(scene.object_positions(rig.scene, rig.data)[0, :2] - start))


def test_without_deflection_guard_an_unsensed_link_knocks_the_object():
    result, moved = _descent_beside_tall_box(None)
    assert not result.contact.any() and not result.stopped_on_contact
    # knocked well over twice as far as the guard lets it move (below); at the speed a 30 Hz
    # camera allows under the 2 mm budget the push is about 2 cm
    assert moved > 0.015


def test_deflection_guard_stops_when_a_link_presses_and_marks_nothing():
    result, moved = _descent_beside_tall_box(0.04)
    assert result.force_stop and not result.contact.any()
    assert moved < 0.006
    grid = OccupancyMap(ProbeGrid())
    assert not grid.record_probe(40, ProbeResult(result.contact, result.tips, result.area, True,
                                                 True, 0.06))


def test_deflection_guard_leaves_a_free_descent_and_a_tip_touch_alone():
    free = Rig([PRESS_BOX], static=True, positions=[(0.3, 0.3)], scenario="paper",
               deflection_guard=0.04).controller.descend()
    assert not free.stopped_on_contact  # reached the table
    touch = Rig([PRESS_BOX], static=True, positions=[(0.0, 0.0)], scenario="paper",
                deflection_guard=0.04).controller.descend()
    assert touch.contact.any() and not touch.force_stop


def test_deflection_guard_is_validated():
    with pytest.raises(ValueError, match="deflection_guard"):
        gym.make("TactoFind/Localize-v1", deflection_guard=-0.1, **FAST)


def _sensing(**world):
    settings = WorldSettings.from_keywords("paper", {"contact_latency": 0.0, **world},
                                           {"num_objects": 1})
    model = SensingModel(settings, 0.0025)
    model.rng = np.random.default_rng(0)
    return model


class _Readout:
    """A fixed sensor input: the same force on every tip (N), a real touch's area (cm^2)."""

    def __init__(self, force: float, area: float = 0.3):
        self.force, self.touch_area = np.full(3, force), np.full(3, area)

    def forces(self):
        return self.force

    def area(self):
        return self.touch_area

    def tips(self):
        return np.zeros((3, 3))


def _frames(model, force: float, substeps: int = 60000) -> list:
    """Every reading delivered over ``substeps`` substeps of a constant force."""
    readout, readings, last = _Readout(force), [], None
    for _ in range(substeps):
        model.advance(1, readout)
        if model.latest is not last:
            last = model.latest
            readings.append(last)
    return readings


def _reported_fraction(model, force: float) -> tuple[float, int]:
    """(fraction of tip readings that report contact, number of tip readings)."""
    contact = np.array([r.contact for r in _frames(model, force)])
    return float(contact.mean()), contact.size


def test_misses_occur_at_their_rate():
    rate = 0.2
    got, readings = _reported_fraction(_sensing(contact_miss_rate=rate), force=1.0)
    assert 1 - got == pytest.approx(rate, abs=4 * np.sqrt(rate * (1 - rate) / readings))


def test_false_contacts_occur_at_their_rate():
    rate = 0.05
    got, readings = _reported_fraction(_sensing(false_contact_rate=rate), force=0.0)
    assert got == pytest.approx(rate, abs=4 * np.sqrt(rate * (1 - rate) / readings))


def test_debounce_passes_false_contacts_only_in_runs_of_frames():
    rate = 0.3
    got, readings = _reported_fraction(_sensing(false_contact_rate=rate, contact_debounce=2),
                                       force=0.0)
    # a frame counts when it and the frame before are both false: rate squared
    assert got == pytest.approx(rate**2, abs=4 * np.sqrt(rate**2 * (1 - rate**2) / readings))


@pytest.mark.parametrize("debounce", [1, 2, 3])
def test_debounce_reports_a_steady_contact_after_n_minus_1_frames(debounce):
    frames = _frames(_sensing(contact_debounce=debounce), force=1.0, substeps=100)
    contact = np.array([r.contact.all() for r in frames])
    first = int(np.argmax(contact))
    assert contact[first:].all() and first == debounce - 1


def test_readings_are_taken_once_per_camera_frame_and_held():
    model = _sensing(false_contact_rate=0.5)
    readout, held = _Readout(0.0), []
    for _ in range(400):
        model.advance(1, readout)
        held.append(model.latest.frame_substep)
    changes = np.flatnonzero(np.diff(held)) + 1
    gaps = np.diff(np.array(held)[changes])
    assert set(gaps.tolist()) <= {13, 14} and abs(gaps.mean() - 1 / (30 * 0.0025)) < 0.2


def test_onset_is_quantised_to_frames_then_one_latency_late():
    """A touch beginning at any substep phase of a frame is known between the latency and
    the latency plus one frame later: every delay in that range occurs."""
    latency_steps, period = 12, 1 / (30 * 0.0025)
    delays = []
    for onset in range(100, 100 + 14):
        model = _sensing(contact_latency=latency_steps * 0.0025)
        for _ in range(onset):
            model.advance(1, _Readout(0.0))
        touch = _Readout(1.0)
        for step in range(1, 60):
            model.advance(1, touch)
            if model.latest.contact.all():
                delays.append(step)
                break
    assert min(delays) >= latency_steps + 1 and max(delays) <= latency_steps + math.ceil(period)
    assert len(set(delays)) >= 13  # every phase of the frame gives its own delay


def test_a_false_contact_reports_what_a_real_one_does():
    """No reading tells a false contact from a real one: both report contact, an area drawn
    as real areas are, and logged tip positions; an unreported real touch reports no area."""
    false = _frames(_sensing(false_contact_rate=1.0), force=0.0, substeps=4000)
    real = _frames(_sensing(), force=1.0, substeps=4000)
    for reading in false + real:
        assert reading.contact.all() and (reading.area > 0).all() and reading.tips is not None
    false_areas = np.concatenate([r.area for r in false])
    assert np.median(false_areas) == pytest.approx(sensing_model.FALSE_AREA_MEDIAN, rel=0.2)
    missed = _frames(_sensing(contact_miss_rate=1.0), force=1.0, substeps=400)
    assert all(not r.contact.any() and not r.area.any() for r in missed)


def _mid_air_stops(debounce: int, seeds=range(8)) -> int:
    """Descents over the empty table, with 2 % false contacts per reading, that stop early."""
    stops = 0
    for seed in seeds:
        rig = Rig([PRESS_BOX], static=True, positions=[(0.15, 0.15)], scenario="paper",
                  seed=seed, false_contact_rate=0.02, contact_debounce=debounce)
        stops += rig.controller.descend().stopped_on_contact
    return stops


def test_debounce_lets_descents_through_false_contacts():
    # A lone false frame (3 tips x 2 % per frame) stops a plain descent within ~17 frames:
    # nearly every descent stops. With a debounce of 2 only two false frames in a row do, at
    # 3 x 0.02^2 per frame: over a full descent to the table here (about 350 frames) that is
    # 1 - (1 - 0.0012)^350 = 0.34 per descent, 2.7 of 8 expected (sd 1.3).
    assert _mid_air_stops(1) >= 6
    assert _mid_air_stops(2) <= 4


def _object_contact_frictions(env, steps: int = 6) -> tuple[list, list]:
    """Sliding friction of every contact with an object, and of those with a fingertip."""
    base = env.unwrapped
    objects = set(np.concatenate([o.geoms for o in base.world.scene.objects]).tolist())
    tips = set(base.world.hand.tip_geoms.tolist())
    seen, tip_pairs = [], []

    def watch():
        d = base.data
        for i in range(d.ncon):
            g = set(d.contact.geom[i].tolist())
            if g & objects:
                seen.append(d.contact.friction[i, 0])
                if g & tips:
                    tip_pairs.append(d.contact.friction[i, 0])

    base.substep_callback = watch  # the controller made at reset calls it every substep
    layout = base.action_layout
    env.reset(seed=0)
    occupied = np.flatnonzero(np.linalg.norm(
        base.grid.centers[:, None] - base.world.object_positions()[None, :, :2], axis=2).min(1) < 0.03)
    for cell in occupied[:steps]:
        env.step(layout.encode("probe", int(cell)))
    return seen, tip_pairs


def test_friction_reaches_every_object_contact_fingertips_included():
    env = gym.make("TactoFind/Localize-v1", num_objects=2, friction=0.1, **FAST)
    seen, tip_pairs = _object_contact_frictions(env)
    assert seen and tip_pairs
    np.testing.assert_allclose(seen, 0.1)


def test_tip_friction_makes_grippier_tips():
    env = gym.make("TactoFind/Localize-v1", num_objects=2, friction=0.1, tip_friction=1.0, **FAST)
    _, tip_pairs = _object_contact_frictions(env)
    assert tip_pairs
    np.testing.assert_allclose(tip_pairs, 1.0)


def _closest_pair_gap(env) -> float:
    base = env.unwrapped
    model, data, objects = base.model, base.data, base.world.scene.objects
    mujoco.mj_forward(model, data)
    return min(
        mujoco.mj_geomDistance(model, data, int(ga), int(gb), 0.2, None)
        for a, b in itertools.combinations(objects, 2) for ga in a.geoms for gb in b.geoms
    )


def test_clustered_scenes_have_touching_objects():
    env = gym.make("TactoFind/Localize-v1", num_objects=3, min_gap=0.0, clustered=True, **FAST)
    gaps = []
    for seed in range(6):
        env.reset(seed=seed)
        gaps.append(_closest_pair_gap(env))
    assert sum(g < 0.003 for g in gaps) >= 5, gaps


def test_default_scenes_keep_objects_apart():
    env = gym.make("TactoFind/Localize-v1", num_objects=3, **FAST)
    for seed in range(4):
        env.reset(seed=seed)
        assert _closest_pair_gap(env) > 0.005


def test_hidden_k_removes_it_from_observations_and_the_answer_names_it():
    shown = gym.make("TactoFind/Localize-v1", **FAST)
    hidden = gym.make("TactoFind/Localize-v1", known_num_objects=False, **FAST)
    assert "num_objects" in shown.observation_space.spaces
    assert "num_objects" not in hidden.observation_space.spaces
    assert hidden.unwrapped.action_layout.shapes["done"] == (8,)
    obs, _ = hidden.reset(seed=0)
    assert "num_objects" not in obs


def test_config_shows_the_scenario_and_explicit_keywords_override_it():
    env = gym.make("TactoFind/Localize-v1", scenario="hard", num_objects=3, **FAST)
    config = env.unwrapped.config
    assert config["scenario"] == "hard" and config["num_objects"] == 3
    assert config["contact_miss_rate"] == 0.05 and config["clustered"] is True
    ideal = gym.make("TactoFind/Localize-v1", scenario="ideal", **FAST).unwrapped.config
    assert ideal["contact_latency"] == 0.0 and ideal["force_guard"] == 2.0


@pytest.mark.parametrize("kwargs,words", [
    ({"scenario": "easy"}, ["scenario", "paper", "ideal"]),
    ({"contact_latency": -0.01}, ["contact_latency", "0.1"]),
    ({"contact_miss_rate": 1.5}, ["contact_miss_rate", "1"]),
    ({"poses": "lying"}, ["poses", "stable", "any"]),
    ({"force_guard": 0.0}, ["force_guard"]),
    ({"min_gap": 0.5}, ["min_gap"]),
    ({"stop_deceleration": 0.0}, ["stop_deceleration"]),
])
def test_bad_world_keywords_name_the_parameter(kwargs, words):
    with pytest.raises(ValueError) as info:
        gym.make("TactoFind/Localize-v1", **FAST, **kwargs)
    for word in words:
        assert word in str(info.value)


FAST_TASKS = {  # small, quick configurations of each task
    "TactoFind/Localize-v1": dict(grid_size=0.1),
    "TactoFind/Identify-v1": dict(num_objects=2),
    "TactoFind/Grasp-v1": dict(),
    "TactoFind/Retrieve-v1": dict(grid_size=0.1, num_objects=2),
}


@pytest.mark.parametrize("scenario", tuple(SCENARIOS))
@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
def test_every_scenario_runs_a_scripted_episode(task_id, scenario):
    kwargs = {**FAST, **FAST_TASKS[task_id]}
    kwargs.setdefault("num_objects", 3 if scenario in ("clutter", "hard") else None)
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    env = gym.make(task_id, scenario=scenario, **kwargs)
    info, steps = run_episode(env, scripted_policy(env), seed=0)
    assert steps >= 1 and "is_success" in info and "physics_error" not in info
    for key in ("displacement", "max_displacement", "tipped"):
        assert key in info
    env.close()
