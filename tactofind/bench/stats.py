"""Intervals and the Markdown a table is written in: every table's numbers and lines come
from here. A rate (a list of bools) prints with its 95 % Wilson interval (SciPy's
``binomtest(...).proportion_ci(method="wilson")``), any other metric as mean ± the half-width
of its 95 % t interval; neither ever prints "± 0.0" for a rate that is all one way."""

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


CONFIDENCE = 0.95
INTERVALS = ("Rates: the share with its 95 % Wilson interval in brackets; other metrics: "
             "mean ± the half-width of the 95 % t interval over scenes.")


def wilson(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``n`` (SciPy's ``binomtest``);
    (0, 1) when there are no trials."""
    if n <= 0:
        return 0.0, 1.0
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence, method="wilson")
    return float(ci.low), float(ci.high)


def t_half_width(values, confidence: float = CONFIDENCE) -> float:
    """Half-width of the t interval of the mean of the finite ``values`` (NaN below 2)."""
    mean, se = mean_se(values)
    n = int(np.isfinite(np.asarray(values, float)).sum())
    if n < 2 or not math.isfinite(se):
        return float("nan")
    return float(stats.t.ppf(0.5 + confidence / 2, n - 1) * se)


def is_rate(values) -> bool:
    """Whether ``values`` are outcomes (bools), whose summary is a rate."""
    return len(values) > 0 and all(isinstance(v, (bool, np.bool_)) for v in values)


def fmt_rate(values, digits: int = 1) -> str:
    """'62.5 % [48.3, 75.1]': the share of True in percent and its 95 % Wilson interval."""
    n, k = len(values), int(sum(bool(v) for v in values))
    if n == 0:
        return "-"
    low, high = wilson(k, n)
    return f"{100 * k / n:.{digits}f} % [{100 * low:.{digits}f}, {100 * high:.{digits}f}]"


def fmt_mean_se(values, scale: float = 1.0, digits: int = 1, unit: str = "") -> str:
    """A metric's cell: a rate (bools) as ``fmt_rate``; else '12.3 ± 0.4 unit', the mean
    (values times ``scale``) ± its 95 % t half-width (no ± from one value or when every value
    is the same); '-' when there are none."""
    values = [v for v in values if v is not None]
    if is_rate(values):
        return fmt_rate(values, digits)
    scaled = np.asarray(values, float) * scale
    mean, _ = mean_se(scaled)
    if not math.isfinite(mean):
        return "-"
    half = t_half_width(scaled)
    half_txt = ""
    if math.isfinite(half) and half > 0:  # below the last digit shown: say so, never "± 0.0"
        half_txt = (f" ± {half:.{digits}f}" if round(half, digits) > 0
                    else f" ± <{10 ** -digits:.{digits}f}")
    return f"{mean:.{digits}f}{half_txt}{(' ' + unit) if unit else ''}"


def metric_cells(records: list[dict], columns) -> str:
    """``| a | b | ...`` cells (``fmt_mean_se``), one per (record key, scale, digits, unit)."""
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
