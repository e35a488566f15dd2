"""Golden episodes: behaviour recorded before a refactor is reproduced after it.

tests/golden/episodes.json holds three worlds (see ``episodes.WORLDS``).

- ``ideal`` (keys ``{task}/{mode}/{seed}``): first recorded at commit 5defc1a, before the World
  architecture, and reproduced after it unchanged. Re-recorded once, under scenario="ideal", when
  force-guard stops stopped marking cells occupied (the sole change: with the old rule patched
  back in, the ideal world reproduced the first recording exactly). Its scripted episodes replay
  the older, higher grasp (policy variant "high_grasp"): a policy change, not an env one. Two
  scripted episodes were re-recorded when the shipped touch encoder was retrained (another policy
  change): in Identify-v0 seed 0 and Retrieve-v0 seed 2 every action but the last matched, and the
  last, the answer, is the encoder's choice.
- ``paper/`` (the default scenario and policy, scripted and joint) and ``twin/`` (the kinematic
  twin's primitive tasks, scripted): recorded at commit 0313bd4, before the settings schema, and
  reproduced after it unchanged.

Re-recorded in all three worlds when scenes stopped keeping the pool's (family-grouped) order,
which told agents where the target's family sat: the 27 scripted episodes of Localize-v0,
Identify-v0 and Retrieve-v0. Their scenes place the objects in the order drawn, so a seed puts
the same objects in other places (and, where a placement is redrawn, draws another set); nothing
else changed. Grasp-v0 (one object) and every joint episode reproduced unchanged.

Re-recorded in the two physics worlds (``ideal`` and ``paper/``) when island sleeping came on
(world setting ``island_sleep``): a resting object stops being simulated, so the first touch
finds it exactly at rest. Every joint episode and most scripted ones keep their actions; the
joint Grasp-v0 rewards (lift shaping) moved by at most 2e-6, most displacements by under a
millimetre, and a few pushes amplified the difference (``paper/`` Localize-v0 seed 1: 4.7 to
7.0 cm). The scripted actions diverge from some tap on in Identify-v0 seeds 0 and 2 (the
answer changes: failure to success, success to failure), ``paper/`` Identify-v0 seed 1 (same
answer) and ``paper/`` Retrieve-v0 seed 1 (success to failure). Over 30 development scenes per
task the success rates agree (benchmarks/results/agreement_island_sleep.md). The faster
per-substep loop of guarded moves, just before, reproduced every golden bit for bit. The
twin's nine goldens were re-recorded once its reset settles as the physics world's does, with
island sleeping (so a seed gives both fidelities the same scene): every action and outcome is
the same, only the figures moved with the settled poses (by about 0.01 mm).

Re-recorded in ``paper/`` when readings came at the camera rate (fc4c9f7: a reading per 30 Hz
frame, delivered a latency later; guarded speeds capped for the longest delay; joint control
through the same sensing model): the default world's scripted episodes, whose moves are slower
and stop up to a frame later (some outcomes flip). The ``ideal`` world, whose sensor reads
every substep with no delay, reproduced bit for bit. The Retrieve-v0 episodes of all three
worlds were re-recorded for their info only when ``identified`` became the matched-candidate
test (59f21ff): the same actions and rewards.

Re-recorded in ``paper/`` when moves stopped timing out at those capped speeds: a guarded move
or a closing of the fingers gives up after the longer of its fixed timeout (8 s, 2 s) and 1.5
times its travel time, where the fixed 2 s had cut 22 of 49 closings of ``paper/``
Identify-v0 seed 100 short. Localize-v0 seeds 0 and 2 keep every action (center errors
moved); Grasp-v0 seeds 1 and 2 flip (failure to success, success to failure); Identify-v0
seeds 0, 1, 2 diverge after 23, 30 and 34 actions (seed 1 failure to success); Retrieve-v0
seeds 0, 1, 2 after 121, 93 and 99 (same outcomes). Every other golden reproduced, and the
lazy stepping of moves (the sensing model looked at only when a frame or delivery is due)
before it reproduced every golden bit for bit. With it the default ``time_cost`` went from
0.005 to 0.001 per simulated second: every golden's rewards (and ``reward_time``) were
re-recorded, with the same actions and every other figure unchanged. The twin's Localize-v0
seeds 0 and 1 were re-recorded when its reset brought body positions up to date with the
settled qpos (the settle's last substep had left them behind): the same actions; displacement
up to 5e-6 m is now 0, as a world that never moves objects reports.

The 12 joint episodes of ``paper/`` were re-recorded when joint readings gained encoder noise
(world setting ``joint_encoder_noise``, 4.4e-4 rad in the default world, 0 in ``ideal``): only
the observed ``joints`` moved (by at most 7.5e-4 rad); rewards, contacts and areas reproduced,
and so did every scripted episode (no scripted policy reads the joints) and every ``ideal`` and
``twin/`` golden. The same change took each observed contact's area from the reading that
reported the contact (not the latest reading): no golden's figures moved.

The keys name the tasks as recorded, by their ``-v0`` ids; since the ids became ``-v1`` (a new
version for the changes each task's Version History lists since ``-v0``, every one of them
recorded here already) an episode makes the task's current id, and every golden reproduced.

The scripted Localize-v0 and Retrieve-v0 episodes of ``ideal`` and ``paper/`` (12) were
re-recorded when a guarded descent went straight down from the mount's setpoint instead of
from where the servo had the mount (which was up to the 1 mm arrival tolerance off the cell,
so the probe line drifted sideways): ten keep every action (center errors moved: ``ideal`` by
at most 1 mm, ``paper/`` Localize-v0 seed 1 from 1.7 to 3.7 cm after a push), ``paper/``
Retrieve-v0 seeds 1 and 2 part later on (same outcomes). Every Identify-v0 and Grasp-v0,
joint and twin golden reproduced. The free-air fast-forward before it (golden worlds replay
``fast_forward=False``) reproduced every golden bit for bit, and so did the exclusion of the
palm-world collision pairs.

The 15 Identify-v0 and Grasp-v0 episodes of ``paper/`` and ``twin/`` were re-recorded when the
candidate centers started from the scripted localization's measured errors (world setting
``candidate_start="localization"``) instead of isotropic Gaussian noise: replayed with
``candidate_start="noise"`` all 15 reproduced bit for bit, so the start is the only change.
Scripted Identify-v0 keeps its first 44 to 124 actions (``paper/`` seed 2 failure to success);
scripted Grasp-v0's one grasp lands elsewhere (``paper/`` seeds 0 and 2 failure to success);
joint Grasp-v0's shaping rewards moved (the hand starts above another center). ``ideal``
(``"noise"``) reproduced.

Actions must match exactly; rewards and info values to 1e-9 (sums may reorder).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import episodes  # noqa: E402

GOLDEN = json.loads(episodes.GOLDEN_FILE.read_text())
# Info keys added after the recording, on purpose (documented in the task's Version History).
ADDED_INFO_KEYS = {"identified", "localized_and_identified", "max_displacement", "tipped",
                   "success_3cm", "estimated_num_objects", "objects", "families", "surface_tilt",
                   "grasped_near_target", "others_lifted"}


def assert_close(got, want, where: str) -> None:
    if isinstance(want, dict):
        extra = set(got) - set(want) - ADDED_INFO_KEYS
        assert set(want) <= set(got) and not extra, f"{where}: keys {sorted(set(got) ^ set(want))} differ"
        for key in want:
            assert_close(got[key], want[key], f"{where}.{key}")
    elif isinstance(want, list):
        assert len(got) == len(want), f"{where}: length {len(got)} != {len(want)}"
        if want and all(isinstance(w, (int, float, bool)) for w in want):
            np.testing.assert_allclose(np.asarray(got, float), np.asarray(want, float),
                                       rtol=1e-9, atol=1e-9, err_msg=where)
        else:
            for i, (g, w) in enumerate(zip(got, want, strict=True)):
                assert_close(g, w, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9, nan_ok=True), where
    else:
        assert got == want, where


CASES = list(episodes.golden_cases())


@pytest.mark.parametrize(("key", "world", "task", "mode", "seed"), CASES, ids=[c[0] for c in CASES])
def test_episode_unchanged(key, world, task, mode, seed):
    want = GOLDEN[key]
    got = episodes.EPISODES[mode](task, seed, world)
    if mode == "scripted":
        assert got["actions"] == want["actions"]
    assert_close(got, want, key)
