"""The architecture's contracts: the layering (imports parsed with ``ast``), every interface of
the world (World, Motion, ...) met by each of its backends, one ActionLayout per task, per-mode
time limits as truncation, the read-only config, no import-time side effects."""

from __future__ import annotations

import abc
import ast
import importlib
import inspect
import os
import pkgutil
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tactofind_envs
from tactofind_envs import constants as C
from tactofind_envs.actions import ActionLayout
from tactofind_envs.extras import MissingExtraError
from tactofind_envs.world import FIDELITIES
from tactofind_envs.world.base import World

ROOT = Path(__file__).resolve().parents[1]
FAST = dict(object_set="primitives")
LIBRARIES = ("tactofind_envs", "tactofind_policies", "tactofind")

# ---------------------------------------------------------------------------------------------
# Imports, as the parser sees them

# "package.module:function": a function a worker process imports by name (isolated stages).
_WORKER_TARGET = re.compile(r"^([A-Za-z_]\w*(?:\.\w+)+):\w+$")
_DYNAMIC_IMPORTS = {"import_module", "import_extra", "__import__"}


def _module_of(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _imports(path: Path) -> list[tuple[str, int, bool]]:
    """(module, line, runs when the file is imported) for every import in a file.

    Import statements (relative ones resolved), ``from package import submodule`` as the
    submodule, ``importlib.import_module``/``import_extra``/``__import__`` of a literal name,
    and "module:function" names that workers import. The last element is False inside a
    function or an ``if TYPE_CHECKING:`` block."""
    here = _module_of(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, at_import: bool) -> None:
        for child in ast.iter_child_nodes(node):
            runs = at_import and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                        ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((alias.name, child.lineno, runs) for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    anchor = package.split(".")[:len(package.split(".")) - child.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                subs = [f"{base}.{a.name}" for a in child.names if _is_module(f"{base}.{a.name}")]
                if len(subs) < len(child.names):
                    found.append((base, child.lineno, runs))
                found.extend((sub, child.lineno, runs) for sub in subs)
            elif isinstance(child, ast.Call) and child.args:
                func = child.func
                name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
                first = child.args[0]
                if name in _DYNAMIC_IMPORTS and isinstance(first, ast.Constant) \
                        and isinstance(first.value, str):
                    found.append((first.value, child.lineno, runs))
            elif isinstance(child, ast.Constant) and isinstance(child.value, str):
                target = _WORKER_TARGET.match(child.value)
                if target and target.group(1).split(".")[0] in LIBRARIES:
                    found.append((target.group(1), child.lineno, False))
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                runs = False
            visit(child, runs)

    visit(ast.parse(path.read_text()), True)
    return found


def _files(package: str):
    return sorted((ROOT / package).rglob("*.py"))


def test_the_import_parser_sees_every_kind_of_import(tmp_path, monkeypatch):
    """The parser the layering tests rely on finds what they must forbid."""
    pkg = tmp_path / "demo_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "sub.py").write_text("")
    (pkg / "mod.py").write_text(
        "import json\nfrom . import sub\nfrom .sub import thing\nfrom typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    import torch\n"
        "trimesh = import_extra('trimesh', 'objects')\n"
        "def f():\n    import ray\n    return importlib.import_module('sphinx')\n"
        "TARGET = 'demo_pkg.sub:run'\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    monkeypatch.setattr(sys.modules[__name__], "LIBRARIES", ("demo_pkg",))
    assert sorted(_imports(pkg / "mod.py")) == sorted([
        ("json", 1, True), ("demo_pkg.sub", 2, True), ("demo_pkg.sub", 3, True),
        ("typing", 4, True), ("torch", 6, False), ("trimesh", 7, True), ("ray", 9, False),
        ("sphinx", 10, False), ("demo_pkg.sub", 11, False)])


# ---------------------------------------------------------------------------------------------
# Layering

# package -> top-level modules it may never import, at import time or later
FORBIDDEN = {
    "tactofind_envs": {"tactofind_policies", "tactofind", "benchmarks", "tests"},
    "tactofind_policies": {"tactofind", "benchmarks", "tests"},
    "tactofind": {"benchmarks", "tests"},
}
# What a core install lacks: tactofind_envs' modules that need an extra
OPTIONAL_MODULES = ("tactofind_envs.objects.builder", "tactofind_envs.dm_env")
_IMPORT_NAME = {"pillow": "PIL", "scikit-learn": "sklearn"}  # distribution -> module, if differs


def _extra_packages() -> set[str]:
    """Top-level modules of every extra's packages (pyproject.toml), none of them core."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = set()
    for requirements in project["optional-dependencies"].values():
        for requirement in requirements:
            name = re.split(r"[\[<>=!~; ]", requirement, maxsplit=1)[0].lower()
            if name != "tactofind":
                names.add(_IMPORT_NAME.get(name, name.replace("-", "_")))
    core = {re.split(r"[\[<>=!~; ]", r, maxsplit=1)[0].lower() for r in project["dependencies"]}
    return names - {_IMPORT_NAME.get(n, n.replace("-", "_")) for n in core}


def _core(module: str) -> bool:
    return module.split(".")[0] == "tactofind_envs" and not any(
        module == m or module.startswith(m + ".") for m in OPTIONAL_MODULES)


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_each_layer_imports_only_the_layers_below(package):
    offenders = [(str(path.relative_to(ROOT)), line, module)
                 for path in _files(package) for module, line, _ in _imports(path)
                 if module.split(".")[0] in FORBIDDEN[package]]
    assert offenders == []


# The world's engine lives in world/: below it, only these of tactofind_envs are imported
WORLD_MAY_IMPORT = ("tactofind_envs.world", "tactofind_envs.constants", "tactofind_envs.paths",
                    "tactofind_envs.objects.catalog")


def test_the_world_imports_nothing_above_it():
    offenders = [(str(path.relative_to(ROOT)), line, module)
                 for path in sorted((ROOT / "tactofind_envs" / "world").rglob("*.py"))
                 for module, line, _ in _imports(path)
                 if module.split(".")[0] == "tactofind_envs" and module != "tactofind_envs"
                 and not any(module == m or module.startswith(m + ".") for m in WORLD_MAY_IMPORT)]
    assert offenders == []


def test_the_engine_modules_live_in_the_world():
    """The package's top level holds what users and tasks meet; the engine sits in world/."""
    engine = ("controllers", "tapping", "grasping", "scene", "hand", "primitives")
    assert [m for m in engine if (ROOT / "tactofind_envs" / f"{m}.py").exists()] == []
    assert all((ROOT / "tactofind_envs" / "world" / f"{m}.py").is_file() for m in engine)


def test_the_core_runtime_loads_no_extra():
    """A module of the core install imports, when it is imported, no package of an extra and no
    module that needs one (so, transitively, ``gym.make`` needs only the core install)."""
    extras = _extra_packages()
    assert {"torch", "trimesh", "coacd", "manifold3d", "PIL", "tqdm", "dm_env", "ray"} <= extras
    offenders = []
    for path in _files("tactofind_envs"):
        if not _core(_module_of(path)):
            continue
        for module, line, runs in _imports(path):
            if runs and (module.split(".")[0] in extras
                         or (module.split(".")[0] == "tactofind_envs" and not _core(module))):
                offenders.append((str(path.relative_to(ROOT)), line, module))
    assert offenders == []


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in graph[node]:
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while not component or component[-1] != node:
                component.append(stack.pop())
            if len(component) > 1:
                cycles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return cycles


def _graph(packages, at_import_only: bool) -> dict[str, set[str]]:
    files = {_module_of(p): p for package in packages for p in _files(package)}
    return {name: {m for m, _, runs in _imports(path)
                   if m in files and m != name and (runs or not at_import_only)}
            for name, path in files.items()}


def test_no_import_circle():
    """No circle among the libraries' imports at import time, and none in the simulator's
    package even through imports inside functions."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles(_graph(LIBRARIES, at_import_only=True)) == []
    assert _cycles(_graph(["tactofind_envs"], at_import_only=False)) == []


def test_libraries_never_name_a_path_into_benchmarks():
    """No path into benchmarks/ (its results folders, as output defaults, aside)."""
    offenders = []
    for package in LIBRARIES:
        for path in _files(package):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                        and re.search(r"(^|/)benchmarks(/|$)", node.value) \
                        and "benchmarks/results" not in node.value:
                    offenders.append((str(path.relative_to(ROOT)), node.lineno, node.value))
    assert offenders == []


def test_tasks_never_touch_data_for_control():
    """Tasks act through the World: no mujoco, no controls or joint state, no hand of their own."""
    offenders = []
    for path in _files("tactofind_envs/tasks"):
        tree = ast.parse(path.read_text())
        for module, line, _ in _imports(path):
            if module.split(".")[0] == "mujoco":
                offenders.append((path.name, line, module))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Attribute):
                continue
            on_self = isinstance(node.value, ast.Name) and node.value.id == "self"
            if node.attr in ("ctrl", "qpos", "qvel", "controller", "mj_step") \
                    or (on_self and node.attr in ("data", "hand", "model")):
                offenders.append((path.name, node.lineno, ast.unparse(node)))
    assert offenders == []


def test_importing_has_no_side_effects():
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = ("import os, tactofind_envs, tactofind_envs.objects, tactofind_envs.tasks.retrieve, "
            "tactofind_policies, tactofind.cli; print(os.environ.get('MUJOCO_GL'))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "None"


# ---------------------------------------------------------------------------------------------
# Interfaces and their backends

def _import_the_package() -> None:
    """Import every module of tactofind_envs (those of a missing extra aside), so that every
    subclass defined anywhere in it exists."""
    for info in pkgutil.walk_packages(tactofind_envs.__path__, "tactofind_envs."):
        try:
            importlib.import_module(info.name)
        except MissingExtraError:
            continue


def _defined_subclasses(cls: type) -> list[type]:
    seen, todo = [], list(cls.__subclasses__())
    while todo:
        sub = todo.pop()
        if sub not in seen:
            seen.append(sub)
            todo.extend(sub.__subclasses__())
    return sorted((s for s in seen if s.__module__.startswith("tactofind_envs.")),
                  key=lambda s: (s.__module__, s.__qualname__))


def _interfaces() -> list[type]:
    """World, and every abstract class of the world layer (Motion, ...)."""
    _import_the_package()
    found = {World}
    for info in pkgutil.iter_modules(importlib.import_module("tactofind_envs.world").__path__,
                                     "tactofind_envs.world."):
        module = importlib.import_module(info.name)
        found.update(c for _, c in inspect.getmembers(module, inspect.isclass)
                     if c.__module__ == module.__name__ and inspect.isabstract(c))
    return sorted(found, key=lambda c: (c.__module__, c.__qualname__))


def _signature_problems(name: str, base, impl) -> list[str]:
    """Why ``impl`` cannot stand where ``base`` is called: a parameter of ``base`` that it does
    not take by the same position, name and kind, a default it drops, or a required one it adds."""
    try:
        b, i = inspect.signature(base), inspect.signature(impl)
    except (TypeError, ValueError):
        return []
    P = inspect.Parameter
    params = list(i.parameters.values())
    positional = [p for p in params if p.kind in (P.POSITIONAL_ONLY, P.POSITIONAL_OR_KEYWORD)]
    var_pos = any(p.kind == P.VAR_POSITIONAL for p in params)
    var_kw = any(p.kind == P.VAR_KEYWORD for p in params)
    problems, matched = [], set()
    for k, bp in enumerate(p for p in b.parameters.values()
                           if p.kind in (P.POSITIONAL_ONLY, P.POSITIONAL_OR_KEYWORD)):
        if k < len(positional):
            ip = positional[k]
            matched.add(ip.name)
            if bp.kind == P.POSITIONAL_OR_KEYWORD and ip.name != bp.name:
                problems.append(f"{name}: parameter {k} is {ip.name!r}, not {bp.name!r}")
            elif bp.default is not P.empty and ip.default is P.empty:
                problems.append(f"{name}: {bp.name!r} lost its default")
        elif not var_pos:
            problems.append(f"{name}: takes no parameter {bp.name!r}")
    for bp in b.parameters.values():
        if bp.kind == P.KEYWORD_ONLY:
            ip = i.parameters.get(bp.name)
            if ip is None or ip.kind not in (P.KEYWORD_ONLY, P.POSITIONAL_OR_KEYWORD):
                if not var_kw:
                    problems.append(f"{name}: takes no keyword {bp.name!r}")
                continue
            matched.add(ip.name)
            if bp.default is not P.empty and ip.default is P.empty:
                problems.append(f"{name}: {bp.name!r} lost its default")
        elif bp.kind == P.VAR_POSITIONAL and not var_pos:
            problems.append(f"{name}: takes no *{bp.name}")
        elif bp.kind == P.VAR_KEYWORD and not var_kw:
            problems.append(f"{name}: takes no **{bp.name}")
    problems += [f"{name}: adds the required parameter {p.name!r}" for p in params
                 if p.name not in matched and p.default is P.empty
                 and p.kind not in (P.VAR_POSITIONAL, P.VAR_KEYWORD)]
    return problems


def _interface_problems(interface: type, backend: type) -> list[str]:
    """What ``backend`` lacks of ``interface``: an abstract member left abstract, a property
    turned into something else, or a method whose signature does not fit the interface's."""
    problems = [f"{name}: not implemented" for name in sorted(
        getattr(backend, "__abstractmethods__", ()))]
    for name, declared in vars(interface).items():
        if name.startswith("_") and name != "__init__" or name in problems:
            continue
        mine = inspect.getattr_static(backend, name)
        if mine is declared:
            continue
        if isinstance(declared, property):
            if not isinstance(mine, property):
                problems.append(f"{name}: a property of the interface, not of the backend")
            continue
        if isinstance(declared, (staticmethod, classmethod)) or inspect.isfunction(declared):
            if not callable(getattr(backend, name)):
                problems.append(f"{name}: not a method")
            elif name != "__init__":
                problems += _signature_problems(name, getattr(interface, name),
                                                getattr(backend, name))
    return problems


def test_the_interface_check_finds_what_a_bad_backend_lacks():
    class Interface(abc.ABC):
        @abc.abstractmethod
        def tap(self, center, level: int, *, fast: bool = False) -> None: ...

        @abc.abstractmethod
        def reset(self, rng) -> None: ...

        @property
        def dt(self) -> float:
            return 0.1

    class Good(Interface):
        def tap(self, center, level: int, *, fast: bool = False, extra: int = 0) -> None: ...

        def reset(self, rng, options=None) -> None: ...

        @property
        def dt(self) -> float:
            return 0.2

    class Bad(Interface):
        def tap(self, centre, level: int, fast: bool) -> None: ...

        dt = 0.2

    assert _interface_problems(Interface, Good) == []
    assert _interface_problems(Interface, Bad) == [
        "reset: not implemented", "tap: parameter 1 is 'centre', not 'center'",
        "tap: 'fast' lost its default", "dt: a property of the interface, not of the backend"]


@pytest.mark.parametrize("interface", _interfaces(), ids=lambda c: c.__qualname__)
def test_every_backend_implements_its_interface(interface):
    """Each subclass defined in the package (one that does not declare itself abstract with
    ``abc.ABC``) implements every abstract member of the interface, and each member it
    overrides keeps the interface's signature."""
    backends = [b for b in _defined_subclasses(interface) if abc.ABC not in b.__bases__]
    if interface is World:
        assert len(backends) >= len(FIDELITIES), backends
    elif inspect.isabstract(interface):
        assert backends, f"{interface.__qualname__} has no implementation in the package"
    problems = {b.__qualname__: _interface_problems(interface, b) for b in backends}
    assert problems == {b.__qualname__: [] for b in backends}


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
    env = gym.make("TactoFind/Localize-v1", friction=0.3, num_objects=2, **FAST)
    config = env.unwrapped.config
    assert config["friction"] == 0.3 and config["num_objects"] == 2 and config["control"] == "primitive"
    with pytest.raises(TypeError):
        config["friction"] = 1.0
    env.close()


def test_joint_time_limit_truncates_with_metrics():
    env = gym.make("TactoFind/Localize-v1", control="joint", num_objects=1, **FAST)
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
    env = gym.make("TactoFind/Grasp-v1", **FAST)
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
