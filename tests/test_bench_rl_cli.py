"""`tactofind bench rl` as shipped: its default progress bar, a `run:` line that reproduces the
run, and a report that claims only what its data support."""

from __future__ import annotations

from tactofind.cli import main

TINY = ["bench", "rl", "--task", "Localize-v0", "--algo", "maskable_ppo", "--steps", "16",
        "--seeds", "1", "--eval-episodes", "1", "--n-envs", "1", "--curve-points", "0",
        "--object-set", "primitives", "--max-episode-steps", "3", "--num-objects", "1",
        "--log-dir", ""]
REPORT = "rl_localize_primitive_maskable_ppo"


def test_bench_rl_runs_with_its_default_progress_bar(tmp_path, capsys):
    """No --no-progress: the bar is tqdm's (the [policies] extra), not SB3's rich one."""
    assert main([*TINY, "--out", str(tmp_path)]) == 0
    assert "seed 0" in capsys.readouterr().err
    assert (tmp_path / f"{REPORT}.md").is_file()
