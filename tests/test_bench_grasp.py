"""The grasp table's causes of failure rest on physics: a pinch holds a surface facing down and
drops one tilted up beyond atan(mu), ``surface_tilt`` measures that tilt, and a firmer squeeze
(``grasp_squeeze``) holds what slips out of the adaptive one."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs  # noqa: F401
from tactofind.bench.grasp import CAUSES, failure_cause, pair_friction
from tactofind_envs.world.primitives import PrimitiveAsset

BALL = PrimitiveAsset("grasp_ball", "sphere", (0.035,), density=300)
CYLINDER = PrimitiveAsset("grasp_cylinder", "cylinder", (0.04, 0.06), density=400)


def _grasp(asset, level: int, **kwargs) -> dict:
    env = gym.make("TactoFind/Grasp-v1", object_set=[asset], candidate_start="noise",
                   candidate_center_noise=0.0, **kwargs)
    env.reset(seed=0)
    *_, info = env.step(env.unwrapped.action_layout.encode("grasp", level))
    info["mu"] = pair_friction(env.unwrapped.config)
    env.close()
    return info


def test_surface_tilt_reads_the_side_of_a_cylinder_as_vertical():
    info = _grasp(CYLINDER, 0)
    assert info["is_success"] and info["caged"]
    assert abs(info["surface_tilt"]) < 2.0


def test_a_ball_gripped_high_squirts_out_unless_the_tips_grip_harder_than_its_slope():
    """Below its equator (surfaces facing down) the ball is held at mu 0.5; on its upper half
    the surface under the tips faces up far more than atan(0.5) = 26.6 deg and the ball drops
    out of a caged grasp. Tips of friction 2 (atan 63.4 deg) hold it at the same height."""
    low = _grasp(BALL, 0)
    assert low["is_success"] and low["surface_tilt"] < -10.0
    high = _grasp(BALL, 5)
    assert high["caged"] and not high["is_success"]
    assert high["surface_tilt"] > math.degrees(math.atan(0.5)) + 10.0
    assert failure_cause({**high, "surface_tilt": high["surface_tilt"]}) == "beyond the friction cone"
    grippy = _grasp(BALL, 5, tip_friction=2.0)
    assert grippy["mu"] == 2.0 and grippy["is_success"]
    assert grippy["surface_tilt"] < math.degrees(math.atan(2.0))


@pytest.mark.parametrize("record, cause", [
    ({"is_success": True, "caged": True, "surface_tilt": 40.0, "mu": 0.5}, None),
    ({"is_success": False, "caged": False, "surface_tilt": 40.0, "mu": 0.5}, "not caged"),
    ({"is_success": False, "caged": True, "surface_tilt": 30.0, "mu": 0.5},
     "beyond the friction cone"),
    ({"is_success": False, "caged": True, "surface_tilt": 30.0, "mu": 1.0}, "slipped"),
    ({"is_success": False, "caged": True, "surface_tilt": None, "mu": 0.5}, "slipped"),
])
def test_failure_causes(record, cause):
    assert failure_cause(record) == cause
    assert cause is None or cause in CAUSES


def test_pair_friction_follows_the_object_unless_the_tips_are_set():
    assert pair_friction({"friction": 0.25, "tip_friction": None}) == 0.25
    assert pair_friction({"friction": 0.25, "tip_friction": 1.0}) == 1.0
    assert pair_friction({"friction": 0.5, "tip_friction": 0.1}) == 0.5


def test_twin_reports_a_surface_tilt_of_the_same_sign():
    """The kinematic twin's grasp fills ``surface_tilt`` from its own contact normals."""
    env = gym.make("TactoFind/Retrieve-v1", num_objects=1, object_set=[BALL], fidelity="kinematic")
    env.reset(seed=0)
    world = env.unwrapped.world
    center = world.object_positions()[0, :2]
    assert world.grasp(center, 0).surface_tilt < -10.0
    assert world.grasp(center, 5).surface_tilt > 20.0
    assert np.isnan(world.grasp(center + 0.2, 0).surface_tilt)  # nothing under the tips


HEAVY_CYLINDER = PrimitiveAsset("heavy_cylinder", "cylinder", (0.04, 0.06), density=1200)


@pytest.mark.parametrize("squeeze, held", [(None, False), (0.36, True)])
def test_a_firm_squeeze_holds_a_heavy_cylinder_the_adaptive_squeeze_drops(squeeze, held):
    """0.72 kg at mu 0.5 needs 4.7 N per tip. The adaptive rule stops at 0.12 rad (0.6 N m at
    J1, about 4 N at the tip) once the tips report contact area, and the cylinder slips out;
    ``grasp_squeeze=0.36`` (1.8 N m) holds it."""
    assert HEAVY_CYLINDER.mass == pytest.approx(0.72, abs=0.01)
    info = _grasp(HEAVY_CYLINDER, 0, grasp_squeeze=squeeze)
    assert info["caged"] and abs(info["surface_tilt"]) < 2.0
    assert info["is_success"] == held, info["lift"]


def test_grasp_squeeze_is_validated_and_in_the_config():
    assert gym.make("TactoFind/Grasp-v1", grasp_squeeze=0.36).unwrapped.config["grasp_squeeze"] == 0.36
    assert gym.make("TactoFind/Grasp-v1").unwrapped.config["grasp_squeeze"] is None
    for bad in (0.9, 0.0, "firm"):
        with pytest.raises(ValueError, match="grasp_squeeze"):
            gym.make("TactoFind/Grasp-v1", grasp_squeeze=bad)


def test_false_contacts_stop_closing_fingers_unless_debounced():
    """The hard scenario's failure mode, isolated: 1 % false contacts per reading stop the
    fingers of a caging grasp short, so none of these grasps cages; a contact that must hold
    over 2 readings cages half of them again (the grasp table's "hard, contact debounce 2")."""
    from tactofind.bench.runner import scripted_episode

    def caged(**kwargs):
        return sum(bool(scripted_episode("TactoFind/Grasp-v1", "tactofind", seed,
                                         object_split="val", **kwargs)[0]["caged"])
                   for seed in range(600_000, 600_006))

    assert caged(false_contact_rate=0.01) == 0
    assert caged(false_contact_rate=0.01, contact_debounce=2) >= 3
