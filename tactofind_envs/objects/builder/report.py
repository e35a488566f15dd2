"""The import report: a summary table, ``import_report.md`` / ``.json`` and a contact sheet.

The table has one row per object (object, faces, parts, method, seconds, warnings); refused and
failed files follow with their reasons, then every attempt of every object that needed more
than the first method. Written by ``tactofind objects import`` into its ``--out`` folder.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from tactofind_envs.atomic import atomic_write
from tactofind_envs.objects.builder.importer import ImportResult


def summary_table(result: ImportResult) -> str:
    """A Markdown table of every object (the summary the command prints)."""
    lines = ["| object | faces | parts | method | seconds | warnings |",
             "|---|---:|---:|---|---:|---|"]
    for r in result.reports:
        method = r.method if r.usable else r.status.upper()
        if r.status == "cached":
            method += " (cached)"
        warnings = "; ".join(r.warnings).replace("|", "/") or "-"
        lines.append(f"| {r.name} | {r.faces} | {r.parts if r.usable else '-'} | {method} "
                     f"| {r.seconds:.1f} | {warnings} |")
    return "\n".join(lines)


def _counts_line(result: ImportResult) -> str:
    return ", ".join(f"{k}: {v}" for k, v in sorted(result.counts().items()))


def report_markdown(result: ImportResult, command: str = "") -> str:
    usable = sum(r.usable for r in result.reports)
    out = [f"# Import report: {result.folder}", ""]
    if command:
        out += [f"Command: `{command}`", ""]
    out += [f"{usable} of {len(result.reports)} meshes usable; {result.jobs} worker(s), time "
            f"limit {result.timeout:g} s per mesh, {result.seconds:.1f} s in all.",
            f"Methods and outcomes: {_counts_line(result)}.", "", summary_table(result), ""]
    bad = [r for r in result.reports if not r.usable]
    if bad:
        out += ["## Refused or failed", ""]
        out += [f"- `{r.files[0]}` ({r.status}): {r.reason}" for r in bad]
        out.append("")
    retried = [r for r in result.reports if len(r.attempts) > 2]
    if retried:
        out += ["## Attempts of objects that needed a fallback", ""]
        for r in retried:
            steps = "; ".join(f"{a['method']}: {a['outcome']} ({a['seconds']:.1f} s)"
                              + (f" {a['detail']}" if a["detail"] and a["outcome"] != "ok"
                                 else "") for a in r.attempts)
            out.append(f"- {r.name}: {steps}")
        out.append("")
    return "\n".join(out)


def report_json(result: ImportResult, command: str = "") -> dict:
    return {"folder": result.folder, "command": command, "jobs": result.jobs,
            "timeout_s": result.timeout, "seconds": result.seconds, "counts": result.counts(),
            "objects": [dataclasses.asdict(r) for r in result.reports]}


def write_report(result: ImportResult, out: Path, command: str = "", sheet: bool = True,
                 size: int = 160) -> list[Path]:
    """Write import_report.md, import_report.json and (with usable objects) sheet.png."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [atomic_write(out / "import_report.md", report_markdown(result, command)),
             atomic_write(out / "import_report.json",
                          json.dumps(report_json(result, command), indent=1) + "\n")]
    if sheet and result.assets:
        from tactofind_envs.objects.builder.sheet import contact_sheet

        paths.append(contact_sheet(result.assets, out / "sheet.png", size=size))
    return paths


__all__ = ["summary_table", "report_markdown", "report_json", "write_report"]
