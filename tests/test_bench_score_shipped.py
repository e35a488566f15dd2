"""tactofind.bench.shipped: a shipped agent re-scored with the config it was trained with."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tactofind.bench import shipped
from tactofind_policies.learned import AGENTS_DIR

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def test_an_agent_is_evaluated_with_the_observations_and_seeds_it_was_trained_for():
    meta = json.loads((AGENTS_DIR / "identify_primitive.json").read_text())
    cfg = shipped.agent_config(meta, 7)
    assert (cfg.similarity, cfg.actions) == (meta["similarity"], meta["actions"])
    assert cfg.env_kwargs == meta["env_kwargs"] and cfg.algo == meta["algo"]
    assert cfg.eval_seed_base == meta["evaluation"]["seeds"][0]
    assert (cfg.eval_fidelity, cfg.eval_episodes) == ("physics", 7)
    assert shipped.agent_config(meta, 7, "kinematic").eval_fidelity == "kinematic"


def test_the_twin_scores_learned_and_scripted_in_the_kinematic_world():
    """--fidelity kinematic evaluates both policies in the twin, where objects stay where they
    are: neither policy displaces an object (under physics both do, by about a centimetre)."""
    result = shipped.score("localize_primitive", episodes=1, fidelity="kinematic")
    assert result["fidelity"] == "kinematic"
    for policy in ("learned", "scripted"):
        (episode,) = result["episodes"][policy]
        assert episode["seed"] == result["seeds"][0]
        assert episode["displacement"] < 1e-6  # metres; physics moves objects by ~1 cm


def test_rescoring_the_joint_grasp_agent_reproduces_its_training_runs_episodes():
    """The shipped joint-control Grasp-v1 agent is the final model of the run published in
    rl_grasp_joint_ppo_warm_start.json; in the world it was trained in its first two
    evaluation episodes come back the same. That world: every body awake (island sleeping came
    later), joint control reading contacts at every substep with no delay (before readings at
    the camera rate, joint control skipped the sensing model), the time reward of then
    (``time_cost`` 0.005), exact joint readings (``joint_encoder_noise`` came later), the
    Gaussian start (``candidate_start="noise"``: starts drawn from the localization's errors
    came later), on the
    objects it was evaluated on then (`train`; RL evaluates on `val` since). One change has no
    setting to undo it: since -v1 an observed contact's area is that of the reading that
    reported the contact (fbd17e8), which the agent observes; its episodes keep their lengths
    and outcomes, and their returns move by at most 0.3 % (measured: 0.24 % on the second)."""
    published = json.loads((RESULTS / "rl_grasp_joint_ppo_warm_start.json").read_text())
    meta = json.loads((AGENTS_DIR / "grasp_joint.json").read_text())
    assert published["config"]["steps"] == meta["steps"]
    assert published["config"]["keep_clone"] == meta["keep_clone"]
    then_world = {"island_sleep": False, "sensor_rate": None, "contact_latency": 0.0,
                  "time_cost": 0.005, "joint_encoder_noise": 0.0, "candidate_start": "noise"}
    result = shipped.score("grasp_joint", episodes=2, world=then_world, object_split="train")
    assert result["eval_object_split"] == "train"
    now = result["episodes"]["learned"]
    then = published["learned"]["0"][:2]
    assert [e["seed"] for e in now] == [e["seed"] for e in then]
    assert [(e["length"], e["is_success"]) for e in now] == \
        [(e["length"], e["is_success"]) for e in then]
    assert [e["return"] for e in now] == pytest.approx([e["return"] for e in then], rel=3e-3)
    assert len(result["episodes"]["scripted"]) == 2


def test_bad_options_name_the_option_and_write_nothing(tmp_path):
    out = tmp_path / "scores"
    for argv in (["--only", "juggle_primitive"], ["--episodes", "0"],
                 ["--only", "grasp_joint", "--fidelity", "kinematic"],
                 ["--fidelity", "fast"]):
        with pytest.raises(SystemExit):
            shipped.main([*argv, "--out", str(out)])
    assert not list(tmp_path.iterdir())


def test_rescoring_some_agents_keeps_the_other_sections_with_their_commit(tmp_path):
    out = tmp_path / "scores"
    common = ["--episodes", "1", "--fidelity", "kinematic", "--out", str(out)]
    assert shipped.main(["--only", "localize_primitive", *common]) == 0
    earlier = json.loads(out.with_suffix(".json").read_text())
    earlier[0]["scored_at"] = "0123abc"
    out.with_suffix(".json").write_text(json.dumps(earlier))
    assert shipped.main(["--only", "retrieve_primitive", *common]) == 0
    both = json.loads(out.with_suffix(".json").read_text())
    assert [r["agent"] for r in both] == ["localize_primitive", "retrieve_primitive"]
    assert both[0]["scored_at"] == "0123abc" and both[1]["scored_at"] != "0123abc"
    assert "Scored at 0123abc" in out.with_suffix(".md").read_text()
    # A section of an agent retrained since (another trained_at) scores an agent no longer shipped.
    both[1]["trained_at"] = "replaced"
    out.with_suffix(".json").write_text(json.dumps(both))
    assert shipped.main(["--only", "localize_primitive", *common]) == 0
    assert [r["agent"] for r in json.loads(out.with_suffix(".json").read_text())] == \
        ["localize_primitive"]
    # Scores of another world are not mixed in: the error names --out, nothing is rewritten.
    before = out.with_suffix(".md").read_text()
    with pytest.raises(SystemExit):
        shipped.main(["--only", "localize_primitive", "--episodes", "1", "--out", str(out)])
    assert out.with_suffix(".md").read_text() == before
