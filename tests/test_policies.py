"""Reference policies complete their tasks, through evaluate_policy and from observations only."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image
from stable_baselines3.common.evaluation import evaluate_policy

import tactofind_envs  # noqa: F401
from tactofind_envs.world.primitives import PrimitiveAsset, default_primitives
from tactofind_policies import scripted_policy
from tactofind_policies.base import run_episode
from tactofind_policies.encoder import RadialHistogramMatcher
from tactofind_policies.identification import TappingIdentifyPolicy

CYLINDER = PrimitiveAsset("cylinder", "cylinder", (0.04, 0.06), density=400)


class ObservationsOnly(gym.Wrapper):
    """Hides info and the simulator: a policy that still runs reads observations only."""

    def reset(self, **kwargs):
        obs, _ = self.env.reset(**kwargs)
        return obs, {}

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return obs, reward, terminated, truncated, {}

    @property
    def unwrapped(self):
        raise AttributeError("the simulator is hidden from the policy")


def test_grid_probe_localizes_one_object():
    """With exact, instant touch (ideal) the probes find the cylinder without pushing it."""
    env = gym.make("TactoFind/Localize-v1", num_objects=1, object_set=[CYLINDER], scenario="ideal")
    info, steps = run_episode(env, scripted_policy(env), seed=0)
    assert steps == env.unwrapped.grid.num_cells + 1
    assert info["is_success"] and info["center_error"] < 0.03
    assert info["displacement"] < 0.005


def test_grid_probe_in_the_paper_world_moves_the_object():
    """The paper's problem: with late touch and no force guard the same probes that leave the
    cylinder in place in the ideal world push it (here the servos knock it over)."""
    moved = {}
    for scenario in ("ideal", "paper"):
        env = gym.make("TactoFind/Localize-v1", num_objects=1, object_set=[CYLINDER],
                       scenario=scenario)
        info, _ = run_episode(env, scripted_policy(env), seed=0)
        moved[scenario] = info["displacement"]
    assert moved["ideal"] < 0.005 and moved["paper"] > max(0.01, 10 * moved["ideal"]), moved


def test_caging_grasp_lifts_a_cylinder_through_evaluate_policy():
    env = gym.make("TactoFind/Grasp-v1", object_set=[CYLINDER])
    policy = scripted_policy(env)
    successes = []
    for seed in range(3):
        info, _ = run_episode(env, policy, seed)
        successes.append(info["is_success"])
    assert sum(successes) >= 2, successes
    mean_reward, _ = evaluate_policy(policy, env, n_eval_episodes=2, warn=False)
    assert mean_reward > 0.5  # success bonus (+1) and lift potential (+1) minus time cost


def test_the_scripted_grasp_cages_low_and_high_grasp_keeps_the_old_height():
    from tactofind_policies.grasping import DEFAULT_GRASP_LEVEL, HIGH_GRASP_LEVEL

    env = gym.make("TactoFind/Grasp-v1")
    layout = env.unwrapped.action_layout
    obs, _ = env.reset(seed=0)
    assert scripted_policy(env).predict(obs)[0] == layout.encode("grasp", DEFAULT_GRASP_LEVEL) \
        == layout.encode("grasp", 0)
    assert scripted_policy(env, "high_grasp").predict(obs)[0] == layout.encode("grasp", HIGH_GRASP_LEVEL)


def test_a_low_cage_lifts_a_box_the_high_grasp_drops():
    """Development scene 600,001 (a box in the paper's world): caged at 4.5 cm the tips slip
    and the box stays down; caged at 1.5 cm it is lifted and held."""
    env = gym.make("TactoFind/Grasp-v1")
    lifted = {}
    for variant in ("tactofind", "high_grasp"):
        info, _ = run_episode(env, scripted_policy(env, variant), 600_001)
        assert env.unwrapped.world.objects[0].family == "box"
        lifted[variant] = (info["is_success"], info["lift"])
    assert lifted["tactofind"][0] and lifted["tactofind"][1] > 0.10, lifted
    assert not lifted["high_grasp"][0] and lifted["high_grasp"][1] < 0.02, lifted


def _actions(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    actions = []
    for _ in range(400):
        action, _ = policy.predict(obs)
        actions.append(int(action))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return actions, terminated, info
    raise AssertionError("the episode did not end in 400 steps")


def test_tapping_identifies_primitives_from_observations_only():
    env = gym.make("TactoFind/Identify-v1", object_set="primitives")
    policy = TappingIdentifyPolicy(env.unwrapped.action_layout, 5, matcher=RadialHistogramMatcher())
    hidden, terminated, _ = _actions(ObservationsOnly(env), policy, seed=1)
    assert terminated  # it declared a candidate, with no info and no simulator to read
    # The same seed with info visible: the same actions, so the hidden run named the target.
    shown, _, info = _actions(env, policy, seed=1)
    assert shown == hidden
    assert info["is_success"] and info["successful_taps"] > 50


def test_no_relocalization_variant_never_relocalizes():
    env = gym.make("TactoFind/Identify-v1", object_set="primitives", num_objects=3)
    policy = scripted_policy(env, "no_relocalization")
    layout = env.unwrapped.action_layout
    obs, _ = env.reset(seed=1)
    actions = []
    while True:
        action, _ = policy.predict(obs)
        actions.append(int(action))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    names = [layout.decode(a)[0] for a in actions]
    assert "tap" in names and "relocalize" not in names, names


def test_scripted_policy_rejects_unknown_variant_and_joint_control_beyond_grasp():
    env = gym.make("TactoFind/Grasp-v1", object_set="primitives")
    with pytest.raises(ValueError, match="variant"):
        scripted_policy(env, "nonsense")
    joint = gym.make("TactoFind/Identify-v1", object_set="primitives", control="joint")
    with pytest.raises(ValueError, match="primitive"):
        scripted_policy(joint)
    grasp = gym.make("TactoFind/Grasp-v1", object_set="primitives", control="joint")
    with pytest.raises(ValueError, match="primitive"):
        scripted_policy(grasp, "geometric")  # not a grasp variant


def test_particle_filter_estimates_inside_the_bin():
    env = gym.make("TactoFind/Localize-v1", num_objects=1, object_set=default_primitives()[:2])
    policy = scripted_policy(env, "particle_filter")
    info, steps = run_episode(env, policy, seed=0)
    estimate = policy.estimate()
    assert estimate.shape == (1, 2) and np.all(np.abs(estimate) < 0.26)
    assert steps <= env.unwrapped.grid.num_cells


def test_retrieve_cli_writes_its_files(tmp_path, capsys):
    from tactofind.cli import main

    assert main(["retrieve", "--seed", "0", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    wrote = [line for line in out.splitlines() if line.startswith("wrote ")]
    assert len(wrote) == 1, out
    for name in ("occupancy.png", "taps.png"):
        assert str(tmp_path / name) in wrote[0]
        with Image.open(tmp_path / name) as image:
            image.load()
            assert image.width >= 200 and image.height >= 200
            assert np.asarray(image).std() > 5  # a drawn plot, not a blank canvas


def test_retrieve_cli_learned_policy_runs_the_shipped_agent_or_names_what_is_missing(tmp_path,
                                                                                      capsys):
    from tactofind.cli import main
    from tactofind_policies.learned import shipped_agents

    args = ["retrieve", "--seed", "1", "--out", str(tmp_path), "--policy", "learned"]
    if "retrieve_primitive" not in shipped_agents():
        with pytest.raises(FileNotFoundError, match="Retrieve-v1"):
            main(args)
        return
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "grasp: lifted" in out and (tmp_path / "taps.png").exists()


def _map(*blocks, side=9):
    """A side x side occupancy map with the (row0, col0, rows, cols) blocks occupied."""
    grid = np.zeros((side, side))
    for r, c, h, w in blocks:
        grid[r:r + h, c:c + w] = 1
    return grid.ravel()


def test_hidden_k_counts_separate_groups_and_splits_merged_ones_by_area():
    from tactofind_policies.localization import estimate_num_objects

    assert estimate_num_objects(_map()) == 1  # nothing found: one object somewhere
    assert estimate_num_objects(_map((0, 0, 1, 1), (0, 4, 2, 2), (6, 6, 3, 3))) == 3
    # Three objects' worth of touching cells (3 x 7.5): one group, three objects.
    assert estimate_num_objects(_map((0, 0, 3, 7), (3, 0, 1, 2))) == 3
    # The same floor area on a grid of half the cell size is the same count.
    assert estimate_num_objects(_map((0, 0, 6, 14), (6, 0, 2, 4), side=18), cell_size=0.025) == 3


def test_clutter_localization_answers_more_than_one_object_for_a_touching_group():
    """Twin clutter scenes (6 touching objects, K hidden): the map is one group of cells, and
    the scripted answer is no longer 1 object (counting groups, the k_by_groups rule, answered 1:
    0 % success)."""
    env = gym.make("TactoFind/Localize-v1", scenario="clutter", fidelity="kinematic")
    layout = env.unwrapped.action_layout
    answers = []
    for seed in (700_000, 700_001):
        actions, terminated, info = _actions(env, scripted_policy(env), seed)
        name, index = layout.decode(actions[-1])
        assert terminated and name == "done"
        answers.append(index[0] + 1)
    assert min(answers) >= 4 and info["estimated_num_objects"] == answers[-1], answers


def test_k_by_groups_keeps_release_0_2s_count():
    from tactofind_policies.localization import estimate_num_objects

    merged = _map((0, 0, 3, 7), (3, 0, 1, 2))
    assert estimate_num_objects(merged, rule="groups") == 1
    env = gym.make("TactoFind/Localize-v1", scenario="clutter", fidelity="kinematic")
    actions, _, info = _actions(env, scripted_policy(env, "k_by_groups"), 700_000)
    assert info["estimated_num_objects"] == 1 and not info["is_success"]


def test_k_by_spread_reads_the_maps_shape_not_its_area():
    from tactofind_policies.localization import estimate_num_objects

    strip = _map((0, 0, 3, 9))  # three touching 3 x 3 objects in a row: 27 cells
    assert estimate_num_objects(strip) == 4  # the area rule: 27 / 7.5 rounds to 4
    assert estimate_num_objects(strip, rule="spread") == 3
    assert estimate_num_objects(_map((0, 0, 3, 3)), rule="spread") == 1
    assert estimate_num_objects(_map((0, 0, 3, 3), (3, 3, 3, 3)), rule="spread") == 2
    assert estimate_num_objects(_map((0, 0, 3, 3), (5, 5, 3, 3)), rule="spread") == 2
    assert estimate_num_objects(_map(), rule="spread") == 1  # nothing found
    # The same floor shape on a grid of half the cell size gives the same count.
    assert estimate_num_objects(_map((0, 0, 6, 18), side=18), 0.025, "spread") == 3
    assert estimate_num_objects(_map((0, 0, 9, 9)), rule="spread", max_objects=2) == 2


def test_retrieval_answers_k_by_the_variants_rule():
    """Retrieve-v1 with K hidden: the cluster action names the K of the variant's rule (on
    this seed's map the three rules answer 6, 5 and 1)."""
    from tactofind_policies.localization import estimate_num_objects

    env = gym.make("TactoFind/Retrieve-v1", scenario="clutter", fidelity="kinematic")
    layout = env.unwrapped.action_layout
    answers = []
    for variant, rule in (("tactofind", "area"), ("k_by_spread", "spread"), ("k_by_groups", "groups")):
        actions, _, _ = _actions(env, scripted_policy(env, variant), 700_005)
        cluster = next(a for a in actions if layout.decode(a)[0] == "cluster")
        occupied = env.unwrapped.map.occupied
        assert layout.decode(cluster)[1][0] + 1 == estimate_num_objects(occupied, rule=rule)
        answers.append(layout.decode(cluster)[1][0] + 1)
    assert answers == [6, 5, 1]


def test_k_rule_rejects_unknown_rules():
    from tactofind_policies.localization import GridProbePolicy, estimate_num_objects

    with pytest.raises(ValueError, match="rule='size'.*area.*groups.*spread"):
        estimate_num_objects(_map(), rule="size")
    env = gym.make("TactoFind/Localize-v1", scenario="clutter", fidelity="kinematic")
    with pytest.raises(ValueError, match="k_rule='size'"):
        GridProbePolicy(env.unwrapped.action_layout, k_rule="size")


def test_k_by_spread_variant_answers_its_rule_on_a_clutter_episode():
    """On this seed's twin map the area rule answers 6 objects and the spread rule 5."""
    from tactofind_policies.localization import estimate_num_objects

    env = gym.make("TactoFind/Localize-v1", scenario="clutter", fidelity="kinematic")
    layout = env.unwrapped.action_layout
    actions, terminated, info = _actions(env, scripted_policy(env, "k_by_spread"), 700_005)
    name, index = layout.decode(actions[-1])
    occupied = env.unwrapped.map.occupied
    assert terminated and name == "done"
    assert index[0] + 1 == info["estimated_num_objects"] == 5
    assert estimate_num_objects(occupied, rule="spread") == 5
    assert estimate_num_objects(occupied, rule="area") == 6


def test_retrieve_cli_reports_each_phase_consistently_with_info(tmp_path, capsys):
    """The main job prints the K-means answer against the objects at that moment (so its
    candidates' distances agree with the headline error), the identification's choice with
    the scores, the grasp, and a one-line summary."""
    import re

    from tactofind.cli import main

    assert main(["retrieve", "--seed", "0", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("localization"))
    error = float(re.search(r"mean center error ([\d.]+) cm", lines[head]).group(1))
    k = int(re.search(r"K = (\d+)", lines[head]).group(1))
    distances = [float(re.search(r"([\d.]+) cm away", line).group(1))
                 for line in lines[head + 1:head + 1 + k]]
    # each candidate's nearest object is at most as far as its matched one, whose mean is the
    # headline error (to the printed 0.1 cm): both measured against the objects at one moment
    assert len(distances) == k and np.mean(distances) <= error + 0.1, (distances, error)
    assert any(line.startswith("identification") and "chose candidate" in line for line in lines)
    assert any(line.startswith("grasp: lifted") for line in lines)
    assert re.match(r"(SUCCESS: retrieved|FAILURE at (localization|identification|grasp))",
                    [line for line in lines if not line.startswith("wrote")][-1])
