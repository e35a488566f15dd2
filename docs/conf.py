"""Sphinx configuration of the TactoFind docs (Sphinx + MyST + furo).

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The task pages and the copies of the result reports are generated on ``builder-inited``
(docs/generate_pages.py). Docstrings shown by autodoc are written either in reStructuredText
(most modules) or in Markdown (the env classes: tables and ``## Sections``); a docstring with
Markdown tables or headings is rendered by MyST, the others by docutils as usual.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective, new_document

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS))
sys.path.insert(0, str(DOCS.parent))
os.environ.setdefault("MUJOCO_GL", "egl")

import generate_pages  # noqa: E402

project = "TactoFind suite"
author = "The TactoFind suite contributors"
copyright = "The TactoFind suite contributors"
try:
    from importlib.metadata import version as _version

    release = _version("tactofind")
except Exception:  # noqa: BLE001  (the docs also build from a checkout that is not installed)
    release = ""

extensions = ["myst_parser", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "README.md"]
html_theme = "furo"
html_title = "TactoFind suite"
# "primitive" stays a straight-quoted value in tables and prose
smartquotes = False
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
# Methods inherited from Gymnasium and dm_env keep their own (Google-style) docstrings there.
autodoc_inherit_docstrings = False
autodoc_default_options = {"members": True, "undoc-members": False}
# Heavy or optional imports that the API pages do not need to execute.
autodoc_mock_imports = ["ray"]

TASK_CLASSES = {}  # "module.Class" -> the task page's docname, filled on builder-inited


# --- Markdown docstrings -------------------------------------------------------------------
MARKDOWN_HINT = re.compile(r"^\s*(#{1,6} \S|\|.*\|\s*$)", re.M)
HEADING = re.compile(r"^(#{1,6}) (.+?)\s*$")
RST_ROLE = re.compile(r"(?<![{\w]):(py:)?(mod|class|func|meth|attr|data|obj|exc):`")


def _markdown_lines(lines: list[str]) -> list[str]:
    """A Markdown docstring for autodoc: headings become rubrics (a docstring has no
    sections of its own), RST roles MyST roles, all inside the ``markdown-docstring`` directive."""
    out, fenced = [], False
    for line in lines:
        if line.lstrip().startswith("```"):
            fenced = not fenced
        match = None if fenced else HEADING.match(line)
        if match:
            out += ["", f"```{{rubric}} {match[2]}", "```", ""]
        else:
            out.append(line if fenced else RST_ROLE.sub(lambda m: f"{{py:{m[2]}}}`", line))
    return [".. markdown-docstring::", ""] + ["   " + line if line else "" for line in out]


class MarkdownDocstring(SphinxDirective):
    """Its content parsed as MyST Markdown, in place (used for Markdown docstrings)."""

    has_content = True

    def run(self) -> list[nodes.Node]:
        from myst_parser.parsers.sphinx_ import MystParser

        source, line = self.get_source_info()
        document = new_document(f"{source}:{line}", self.state.document.settings)
        MystParser().parse("\n".join(self.content), document)
        return list(document.children)


def process_docstring(app, what, name, obj, options, lines: list[str]) -> None:
    if what == "class" and name in TASK_CLASSES:
        # The task's docstring is its own page: the API lists the class and points there.
        first = lines[0] if lines else ""
        lines[:] = [first, "", f"The task's full page: :doc:`/{TASK_CLASSES[name]}`."]
        return
    if MARKDOWN_HINT.search("\n".join(lines)):
        lines[:] = _markdown_lines(list(lines))


RESULTS_LINK = "](../benchmarks/results/"


def source_read(app, docname: str, source: list[str]) -> None:
    """Pages link the reports as ``../benchmarks/results/X.md``, which works when browsing
    docs/ in the repository; the built docs show the copies in docs/benchmarks/results/."""
    if "/" not in docname:
        source[0] = source[0].replace(RESULTS_LINK, "](benchmarks/results/")


def builder_inited(app) -> None:
    generate_pages.generate()
    for task_id, cls in generate_pages.task_classes().items():
        TASK_CLASSES[f"{cls.__module__}.{cls.__qualname__}"] = \
            f"tasks/{generate_pages.page_name(task_id)}"


def setup(app):
    app.add_directive("markdown-docstring", MarkdownDocstring)
    app.connect("builder-inited", builder_inited)
    app.connect("source-read", source_read)
    app.connect("autodoc-process-docstring", process_docstring)
