"""The built wheel works outside the repository: xml/ and meshes/ ship inside it, the scene
loads, an env resets, and the `tactofind` console script runs."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "setup.py", "README.md", "LICENSE", "tactofind", "tactofind_envs",
           "tactofind_policies", "xml", "meshes")

CHECK = """
import os, sys
import tactofind, tactofind_envs, tactofind_envs.paths as p
from tactofind_envs.tasks.localize import LocalizeEnv
import mujoco
root = os.path.realpath(sys.argv[1])
for package in (tactofind, tactofind_envs):
    assert os.path.realpath(package.__file__).startswith(root), package.__file__
assert not os.path.realpath(str(p.scene_xml())).startswith(sys.argv[2]), p.scene_xml()
mujoco.MjModel.from_xml_path(str(p.scene_xml()))
assert (p.meshes_dir() / "catalog.json").exists()
env = LocalizeEnv(object_set="primitives", num_objects=1)
env.reset(seed=0)
env = LocalizeEnv(object_split="train", num_objects=1)
env.reset(seed=0)
print("OK", tactofind_envs.__file__)
"""


EPISODES = """
import gymnasium as gym
import tactofind_envs
from tactofind_policies import scripted_policy
for task in ("Localize-v1", "Identify-v1", "Grasp-v1", "Retrieve-v1"):
    env = gym.make(f"TactoFind/{task}")
    policy = scripted_policy(env)
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        done = terminated or truncated
    print(task, "success" if info["is_success"] else "failure")
"""


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pkg")
    src = tmp / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "build")
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=ignore)
        elif path.exists():
            shutil.copy2(path, src / name)
    wheels = tmp / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(wheels), str(src)], check=True, cwd=tmp,
    )
    (wheel,) = wheels.glob("tactofind-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True).stdout.strip())
    # The main venv's packages resolve the dependencies; its .pth files (the editable install)
    # are not processed, because a directory added by a .pth line is not a site directory.
    (site / "zz_main_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q",
         str(wheel)], check=True, cwd=tmp,
    )
    return venv, tmp


def test_wheel_installs_and_loads_the_scene_outside_the_repo(installed):
    venv, tmp = installed
    out = subprocess.run(
        [str(venv / "bin" / "python"), "-c", CHECK, str(venv), str(REPO)],
        cwd=tmp, capture_output=True, text=True, env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin",
                                                      "HOME": str(tmp)},
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "OK" in out.stdout


def test_console_script_help(installed):
    venv, tmp = installed
    script = venv / "bin" / "tactofind"
    assert script.exists()
    out = subprocess.run([str(script), "--help"], cwd=tmp, capture_output=True, text=True,
                         env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin", "HOME": str(tmp)})
    assert out.returncode == 0, out.stderr[-3000:]
    assert "usage: tactofind" in out.stdout


def test_wheel_ships_py_typed(installed):
    """PEP 561 markers: type checkers read the installed packages' hints."""
    venv, tmp = installed
    code = ("import importlib.resources as r\n"
            "for name in ('tactofind', 'tactofind_envs', 'tactofind_policies'):\n"
            "    assert r.files(name).joinpath('py.typed').is_file(), name\n"
            "for algo in ('ppo', 'sac'):  # the RL Zoo hyperparameter files\n"
            "    assert r.files('tactofind_policies').joinpath(f'zoo/{algo}.yml').is_file()\n"
            "print('OK')")
    out = _run_outside(venv, tmp, [str(venv / "bin" / "python"), "-c", code])
    assert out.returncode == 0 and "OK" in out.stdout, out.stderr[-3000:]


def _run_outside(venv, tmp, argv):
    return subprocess.run(argv, cwd=tmp, capture_output=True, text=True,
                          env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin", "HOME": str(tmp)})


@pytest.mark.slow
def test_wheel_runs_a_scripted_episode_of_every_task(installed):
    venv, tmp = installed
    out = _run_outside(venv, tmp, [str(venv / "bin" / "python"), "-c", EPISODES])
    assert out.returncode == 0, out.stderr[-3000:]
    assert len(out.stdout.splitlines()) == 4, out.stdout


@pytest.mark.slow
def test_wheel_runs_the_main_job(installed):
    venv, tmp = installed
    out = _run_outside(venv, tmp, [str(venv / "bin" / "tactofind"), "retrieve", "--seed", "0",
                                   "--out", str(tmp / "retrieve_out")])
    assert out.returncode == 0, out.stderr[-3000:]
    assert "localization" in out.stdout
