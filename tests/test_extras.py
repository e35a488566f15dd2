"""Light extras: the environments need only the core install, and a missing extra is a clear
error naming it (tactofind_envs.extras)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tactofind_envs.extras import EXTRAS, MissingExtraError, import_extra, require

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
# Packages of the extras, as a core install lacks them.
NOT_IN_CORE = ("torch", "stable_baselines3", "sb3_contrib", "matplotlib", "tqdm", "tensorboard",
               "trimesh", "coacd", "manifold3d", "rtree", "PIL", "dm_env", "dm_control",
               "imageio", "ray", "sphinx")

WITHOUT_EXTRAS = """
import sys
BLOCKED = set(sys.argv[1].split(","))

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, Block())
import gymnasium as gym
import tactofind_envs
for task in ("Localize-v1", "Identify-v1", "Grasp-v1", "Retrieve-v1"):
    for control in ("primitive", "joint"):
        env = gym.make(f"TactoFind/{task}", control=control)
        env.reset(seed=0)
        env.step(env.action_space.sample())
try:
    import tactofind_policies
except ModuleNotFoundError as error:
    print("policies:", error)
try:
    import tactofind_envs.objects.builder.importer
except ModuleNotFoundError as error:
    print("objects:", error)
print("OK")
"""


def test_every_task_runs_with_no_extra_installed():
    out = subprocess.run([sys.executable, "-c", WITHOUT_EXTRAS, ",".join(NOT_IN_CORE)],
                         capture_output=True, text=True, cwd=ROOT,
                         env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr[-3000:]
    lines = out.stdout.splitlines()
    assert lines[-1] == "OK"
    assert any(line.startswith("policies:") and "pip install 'tactofind[policies]'" in line
               for line in lines), lines
    assert any(line.startswith("objects:") and "pip install 'tactofind[objects]'" in line
               for line in lines), lines


def test_a_missing_package_names_its_extra():
    with pytest.raises(MissingExtraError, match=r"'no_such_package_xyz'.*'video' extra.*"
                                                r"pip install 'tactofind\[video\]'"):
        import_extra("no_such_package_xyz", "video")
    with pytest.raises(MissingExtraError, match=r"tactofind\[objects\]"):
        require("objects", ("no_such_package_xyz",))
    with pytest.raises(ValueError, match="extra='gui' is not one of"):
        import_extra("json", "gui")
    assert import_extra("json", "docs").dumps([1]) == "[1]"


def test_the_extras_named_in_errors_are_the_projects_extras():
    extras = set(PROJECT["optional-dependencies"])
    assert set(EXTRAS) == extras - {"dev"}
    dev = " ".join(PROJECT["optional-dependencies"]["dev"])
    assert all(name in dev for name in EXTRAS), dev  # [dev] installs every extra


def test_the_core_dependencies_hold_no_package_of_an_extra():
    core = {d.split(">")[0].split("<")[0].split("=")[0].strip().lower()
            for d in PROJECT["dependencies"]}
    assert core == {"mujoco", "gymnasium", "numpy", "scipy", "scikit-learn", "threadpoolctl"}
