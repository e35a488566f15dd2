"""`tactofind bench rl` as shipped: its default progress bar, a `run:` line that reproduces the
run, and a report that claims only what its data support."""

from __future__ import annotations

import re
import shlex

import pytest

from tactofind.bench.cli import rl_config
from tactofind.bench.rl import MIN_VERDICT_EPISODES, verdict
from tactofind.bench.stats import wilson
from tactofind.cli import build_parser, main

TINY = ["bench", "rl", "--task", "Localize-v1", "--algo", "maskable_ppo", "--steps", "16",
        "--seeds", "1", "--eval-episodes", "1", "--n-envs", "1", "--curve-points", "0",
        "--object-set", "primitives", "--max-episode-steps", "3", "--num-objects", "1",
        "--log-dir", ""]
REPORT = "rl_localize_primitive_maskable_ppo"


def _comparable(args) -> dict:
    return {k: v for k, v in vars(args).items() if not callable(v)}


def test_bench_rl_runs_with_its_default_progress_bar_and_reports_only_what_it_measured(
        tmp_path, capsys):
    """No --no-progress: the bar is tqdm's (the [policies] extra), not SB3's rich one. The
    run's `run:` line parses back to the same call; without curve points, logs or enough
    episodes, the report shows no curve, no log folder and no verdict."""
    argv = [*TINY, "--out", str(tmp_path)]
    assert main(argv) == 0
    assert "seed 0" in capsys.readouterr().err
    text = (tmp_path / f"{REPORT}.md").read_text()
    (run,) = re.findall(r"^- run: `tactofind (.*)`", text, flags=re.M)
    again, original = build_parser().parse_args(shlex.split(run)), build_parser().parse_args(argv)
    assert _comparable(again) == _comparable(original)
    assert rl_config(again) == rl_config(original)
    assert "--curve-points 0" in run and "--log-dir ''" in run
    assert not (tmp_path / f"{REPORT}.png").exists()
    assert "learning curve" not in text and "Curve:" not in text and "None/" not in text
    assert "**Too few episodes for a verdict**" in text and "ties" not in text


@pytest.mark.parametrize("extra", [[], ["--no-progress", "--ship", "--workers", "2",
                                        "--env-kwargs", '{"time_cost": 0.001}',
                                        "--object-split", "val", "--out", "a b"]])
def test_run_line_reparses_to_the_same_config(extra):
    from tactofind.bench.cli import _flags

    args = build_parser().parse_args([*TINY, *extra])
    again = build_parser().parse_args(["bench", "rl", *shlex.split(_flags(args))])
    assert _comparable(again) == _comparable(args)
    assert rl_config(again) == rl_config(args)


def _results(learned: int, scripted: int, n: int) -> dict:
    episode = lambda success: {"is_success": success, "return": float(success), "length": 1}  # noqa: E731
    return {"metrics": (),
            "learned": {0: [episode(i < learned) for i in range(n)]},
            "scripted": [episode(i < scripted) for i in range(n)]}


def test_verdict_needs_its_stated_episodes_and_separated_intervals():
    few = MIN_VERDICT_EPISODES - 1
    assert verdict(_results(few, 0, few)).startswith("**Too few episodes for a verdict**")
    n = MIN_VERDICT_EPISODES
    assert verdict(_results(n, 0, n)).startswith("**Learned beats scripted**")
    assert verdict(_results(0, n, n)).startswith("**Learned does not reach scripted**")
    assert verdict(_results(n // 2, n // 2 + 1, n)).startswith(
        "**Learned and scripted are not told apart**")


def test_wilson_interval():
    low, high = wilson(0, 20)
    assert low == 0.0 and high == pytest.approx(0.1611, abs=1e-3)
    low, high = wilson(10, 20)
    assert (low, high) == (pytest.approx(0.2993, abs=1e-3), pytest.approx(0.7007, abs=1e-3))
    assert wilson(0, 0) == (0.0, 1.0)
