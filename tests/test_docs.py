"""The docs build with no warning, and every registered task has its page, made from its env
class docstring (docs/generate_pages.py)."""

from __future__ import annotations

import html
import importlib.util
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym

import tactofind_envs  # noqa: F401  (registers the ids)

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _generator():
    spec = importlib.util.spec_from_file_location("generate_pages", DOCS / "generate_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _registered() -> list[str]:
    return sorted(task_id for task_id in gym.registry if task_id.startswith("TactoFind/"))


def _first_line(cls) -> str:
    """The docstring's first line as the page shows it: inline code marks gone."""
    return inspect.getdoc(cls).splitlines()[0].replace("`", "")


def _squeezed(text: str) -> str:
    return "".join(text.split())


def _text(page: Path) -> str:
    """The visible text of a built page, without tags and whitespace (``<code>`` splits it)."""
    body = re.sub(r"<(script|style)\b.*?</\1>", "", page.read_text(), flags=re.S)
    return _squeezed(html.unescape(re.sub(r"<[^>]+>", "", body)))


def test_the_generator_makes_one_page_per_registered_id():
    generator = _generator()
    pages = generator.task_pages()
    ids = _registered()
    assert len(ids) >= 4
    assert sorted(pages) == sorted(f"{generator.page_name(task_id)}.md" for task_id in ids)
    for task_id, cls in generator.task_classes().items():
        page = pages[f"{generator.page_name(task_id)}.md"]
        assert page.startswith(f"# {task_id}\n"), task_id
        assert inspect.getdoc(cls).strip() in page, task_id  # the docstring, whole
        assert "## Version History" in page, task_id


def test_every_task_page_opens_with_its_committed_animation():
    generator = _generator()
    for task_id in _registered():
        image = generator.IMAGES_DIR / generator.image_name(task_id)
        assert image.exists(), f"no {image}: run docs/task_images.py"
        assert image.stat().st_size < 400_000, image  # small enough to commit
        page = generator.task_page(task_id, generator.task_classes()[task_id])
        assert f"(../images/tasks/{image.name})" in page.split("| | |")[0], task_id


def test_the_docs_build_without_warnings_and_show_every_task(tmp_path):
    out = tmp_path / "html"
    run = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(DOCS),
         str(out)], capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"},
        timeout=600)
    assert run.returncode == 0, (run.stdout + run.stderr)[-5000:]
    generator = _generator()
    classes = generator.task_classes()
    for task_id in _registered():
        page = out / "tasks" / f"{generator.page_name(task_id)}.html"
        assert page.exists(), f"no built page for {task_id}"
        text = _text(page)
        assert task_id in text, task_id
        assert _squeezed(_first_line(classes[task_id])) in text, task_id
    for name in ("index", "world_settings", "cluster", "results", "api"):
        assert (out / f"{name}.html").exists(), name

