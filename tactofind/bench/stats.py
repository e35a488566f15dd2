"""Mean ± standard error, and the Markdown a table is written in: every table's numbers and
lines come from here."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from tactofind.bench.records import scene_count

# What the paper column of every table compares against: the paper's own simulation.
PAPER_SETUP = ("Paper column: the paper's simulated figures, from PyBullet with 150 scanned and "
               "ShapeNet meshes; ours are a MuJoCo world with generated objects and our "
               "assumptions (latency, deceleration, overtravel budget, gaps: "
               "`tactofind_envs.world.scenarios`), so they compare protocols, not worlds.")


def mean_se(values) -> tuple[float, float]:
    """Mean and standard error of the mean (``scipy.stats.sem``) of the finite values;
    NaN for an empty list, SE NaN for a single value."""
    values = np.asarray(values, float).ravel()
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return float("nan"), float("nan")
    se = float(stats.sem(values)) if len(values) > 1 else float("nan")
    return float(values.mean()), se


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95 % at the default ``z``) of ``successes`` out of ``n``;
    (0, 1) when there are no trials."""
    if n <= 0:
        return 0.0, 1.0
    p = successes / n
    center = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, center - half), min(1.0, center + half)


def fmt_mean_se(values, scale: float = 1.0, digits: int = 1, unit: str = "") -> str:
    """'12.3 ± 0.4 unit' (values times ``scale``); '-' when there are none."""
    mean, se = mean_se(np.asarray(values, float) * scale)
    if not math.isfinite(mean):
        return "-"
    se_txt = f" ± {se:.{digits}f}" if math.isfinite(se) else ""
    return f"{mean:.{digits}f}{se_txt}{(' ' + unit) if unit else ''}"


def metric_cells(records: list[dict], columns) -> str:
    """``| a | b | ...`` cells of mean ± SE, one per (record key, scale, digits, unit)."""
    return " | ".join(fmt_mean_se([r.get(key) for r in records], scale, digits, unit)
                      for key, scale, digits, unit in columns)


def row_lines(records: list[dict], rows, columns, paper: dict) -> list[str]:
    """A Markdown row per table row with records: its metric cells (``columns``), its record
    count (with the diverged scenes among them), its mean wall seconds and the paper's figure
    (``paper[row]``, else '-')."""
    lines = []
    for row in rows:
        got = [r for r in records if r["row"] == row]
        if got:
            lines.append(f"| {row} | {metric_cells(got, columns)} | {scene_count(got)} "
                         f"| {mean_se([r.get('wall') for r in got])[0]:.1f} "
                         f"| {paper.get(row, '-')} |")
    return lines


def family_rates(records: list[dict], key: str = "is_success", family_key: str = "family") -> list[str]:
    """Markdown rows ``| family | rate | n |`` of ``key`` per ``record[family_key]``."""
    groups: dict[str, list] = {}
    for record in records:
        groups.setdefault(record[family_key], []).append(record[key])
    return [table_row(family, fmt_mean_se(groups[family], 100, 1, "%"), len(groups[family]))
            for family in sorted(groups)]


# -- Markdown ------------------------------------------------------------------------------
def table_row(*cells) -> str:
    """``| a | b | c |``: one Markdown table row of the cells (each written with ``str``)."""
    return "| " + " | ".join(str(cell) for cell in cells) + " |"


def table_head(*columns) -> list[str]:
    """A Markdown table's header row and its ``|---|`` rule."""
    return [table_row(*columns), "|" + "---|" * len(columns)]


def markdown_table(columns, rows) -> list[str]:
    """A whole Markdown table: the header of ``columns``, then one line per row of cells."""
    return [*table_head(*columns), *(table_row(*row) for row in rows)]


def family_table(records: list[dict], rate: str, count: str, key: str = "is_success") -> list[str]:
    """The Markdown table ``| family | <rate> | <count> |`` of ``family_rates``."""
    return [*table_head("family", rate, count), *family_rates(records, key)]
