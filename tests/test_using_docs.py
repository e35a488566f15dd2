"""docs/using.md runs as written: every Python block, and every command of its bash blocks,
in one scratch folder, in page order (the dataset block reads what the record command wrote)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "using.md"
BLOCK = re.compile(r"```(python|bash)\n(.*?)```", re.S)


def blocks() -> list[tuple[str, str]]:
    return BLOCK.findall(PAGE.read_text())


def test_the_page_has_every_section_and_is_in_the_toctree():
    text = PAGE.read_text()
    for needle in ("call(\"action_masks\")", "SubprocVecEnv", "GymEnv", "dm_env.load",
                   "rl_zoo3.train", "skip_render_check=True", "RecordVideo", "SubstepVideo",
                   "tactofind record", "minari.load_dataset"):
        assert needle in text, needle
    assert "\nusing\n" in (ROOT / "docs" / "index.md").read_text()


def test_every_snippet_runs(tmp_path, monkeypatch):
    pytest.importorskip("minari")
    pytest.importorskip("rl_zoo3")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari_datasets"))
    (tmp_path / "tactofind_policies").symlink_to(ROOT / "tactofind_policies")  # the zoo files
    env = {**os.environ, "MUJOCO_GL": "egl"}
    for kind, code in blocks():
        if kind == "python":
            exec(compile(code, str(PAGE), "exec"), {"__name__": "using_docs"})
            continue
        command = shlex.split(code.replace("\\\n", " "))
        if command[0] == "python":
            command[0] = sys.executable
        elif command[0] == "tactofind":
            command = [sys.executable, "-m", "tactofind.cli", *command[1:]]
        run = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
        assert run.returncode == 0, (code, run.stdout[-2000:], run.stderr[-3000:])
    assert (tmp_path / "videos" / "localize-episode-0.mp4").exists()
