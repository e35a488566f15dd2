"""The architecture's contracts: layering, the World interface, one ActionLayout per task,
per-mode time limits as truncation, the read-only config, no import-time side effects."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs
from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.world.base import World
from tactofind_envs.world.physics import PhysicsWorld

ROOT = Path(__file__).resolve().parents[1]
FAST = dict(object_set="primitives")


def _imported_modules_of(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield node, [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node, [node.module]


def _imported_modules(package: Path):
    """(file, modules) for every import, and every string naming a policies module."""
    for path in package.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for _, modules in _imported_modules_of(tree):
            yield path, modules
        yield path, [t for t in _code_strings(tree) if t.startswith("tactofind_policies")]


def test_envs_import_nothing_of_policies_or_the_app():
    offenders = [(str(p.relative_to(ROOT)), m) for p, mods in _imported_modules(ROOT / "tactofind_envs")
                 for m in mods if m.split(".")[0] in ("tactofind_policies", "tactofind", "benchmarks")]
    assert offenders == []


def _code_strings(tree):
    """String constants of a module that are not docstrings."""
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))
                  and node.body and isinstance(node.body[0], ast.Expr)
                  and isinstance(node.body[0].value, ast.Constant)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            yield node.value


def test_libraries_never_load_benchmarks():
    """No import of benchmarks and no path into it (results folders, as output defaults, aside)."""
    for package in ("tactofind_envs", "tactofind_policies", "tactofind"):
        for path in (ROOT / package).rglob("*.py"):
            tree = ast.parse(path.read_text())
            for _, modules in _imported_modules_of(tree):
                assert not any(m.split(".")[0] == "benchmarks" for m in modules), path
            for text in _code_strings(tree):
                if re.search(r"(^|/)benchmarks(/|$)", text):
                    assert "benchmarks/results" in text, (path, text)


def test_tasks_never_touch_data_for_control():
    for path in (ROOT / "tactofind_envs" / "tasks").glob("*.py"):
        text = path.read_text()
        for forbidden in (".ctrl", "mj_step", ".qpos", ".controller", "self.data", "self.hand"):
            assert forbidden not in text, f"{path.name} uses {forbidden}"


def test_importing_has_no_side_effects():
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = ("import os, tactofind_envs, tactofind_envs.objects, tactofind_envs.tasks.retrieve, "
            "tactofind_policies, tactofind.cli; print(os.environ.get('MUJOCO_GL'))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "None"


def test_physics_world_implements_the_interface():
    abstract = {name for name in dir(World) if getattr(getattr(World, name), "__isabstractmethod__", False)}
    assert {"probe", "tap", "grasp", "joint_step", "reset"} <= abstract
    assert not getattr(PhysicsWorld, "__abstractmethods__", set())


def test_action_layout_round_trip_and_masks():
    layout = ActionLayout([("probe", {"cell": 4}), ("tap", {"candidate": 2, "level": 3}), ("done", {})])
    assert layout.size == 4 + 6 + 1
    for action in range(layout.size):
        name, index = layout.decode(action)
        assert layout.encode(name, *index) == action
    assert layout.encode("tap", 1, 2) == 9 and layout.describe(9) == "tap(candidate=1, level=2)"
    mask = layout.mask({"tap": np.array([[True, False, True], [False, False, False]])})
    assert mask.tolist() == [True] * 4 + [True, False, True, False, False, False] + [True]
    with pytest.raises(ValueError, match="outside"):
        layout.decode(11)
    with pytest.raises(ValueError, match="indices"):
        layout.encode("tap", 1)


@pytest.mark.parametrize("task_id", tactofind_envs.TASK_IDS)
def test_every_task_exposes_its_layout(task_id):
    env = gym.make(task_id, **FAST)
    layout = env.unwrapped.action_layout
    assert layout.size == env.action_space.n
    env.reset(seed=0)
    assert env.unwrapped.action_masks().shape == (layout.size,)
    env.close()


def test_config_is_a_read_only_mapping_of_the_world():
    env = gym.make("TactoFind/Localize-v0", friction=0.3, num_objects=2, **FAST)
    config = env.unwrapped.config
    assert config["friction"] == 0.3 and config["num_objects"] == 2 and config["control"] == "primitive"
    with pytest.raises(TypeError):
        config["friction"] = 1.0
    env.close()


def test_joint_time_limit_truncates_with_metrics():
    env = gym.make("TactoFind/Localize-v0", control="joint", num_objects=1, **FAST)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    steps, truncated = 0, False
    while not truncated and steps < 401:
        _, _, terminated, truncated, info = env.step(zero)
        steps += 1
        assert not terminated
    assert steps == 400 == env.unwrapped.max_episode_steps
    # A hand held still touches nothing: the end-of-episode metrics are there, and say failure.
    assert not info["is_success"] and info["center_error"] > 0.03
    env.close()


def test_primitive_time_limit_truncates():
    env = gym.make("TactoFind/Grasp-v0", **FAST)
    env.reset(seed=0)
    shift = env.unwrapped.action_layout.encode("shift", 0)
    ends = [env.step(shift)[2:4] for _ in range(20)]
    assert ends[-1] == (False, True) and all(e == (False, False) for e in ends[:-1])
    env.close()


def test_object_friction_matches_the_scene_default():
    import mujoco

    from tactofind_envs import paths

    model = mujoco.MjModel.from_xml_path(str(paths.scene_xml()))
    np.testing.assert_allclose(model.geom_friction[model.geom(C.TABLE_GEOM).id], C.OBJECT_FRICTION)
