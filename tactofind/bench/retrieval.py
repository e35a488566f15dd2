"""Table IV of the paper (simulation): the full scripted retrieval on Retrieve-v1.

Scenes of 3 novel objects (``test`` split, the published one). Per scene, from the episode's
final ``info``: overall success (the target lifted 10 cm and held 1 s), localization success and
center error after clustering, ``identified`` (the grasped candidate stands for the target under
the candidates' one-to-one matching to the objects, ``RetrieveEnv``'s info), the paper's
``localized_and_identified`` (both), successful taps, probes, displacement; and the wall time.
"""

from __future__ import annotations

from tactofind.bench.records import scene_count
from tactofind.bench.runner import scripted_episode, select_rows, target_family
from tactofind.bench.stats import INTERVALS, PAPER_SETUP, family_table, fmt_mean_se, table_head
from tactofind.bench.threads import single_threaded

NAME = "retrieval"
CONFIG = {"env": "TactoFind/Retrieve-v1", "object_split": "test"}
ROWS = {  # name -> (policy variant, env keywords)
    "ours": ("tactofind", {}),
    # the paper's idealised world: the world's share of the gap to the paper's figures (the
    # grasp's own causes are isolated in the grasp table)
    "ours, ideal": ("tactofind", {"scenario": "ideal"}),
}
MAIN_ROW = "ours"
METRICS = {"is_success": bool, "localized": bool, "center_error": float, "identified": bool,
           "localized_and_identified": bool, "grasped_index": int, "target_index": int,
           "successful_taps": int, "probes": int, "displacement": float,
           "max_displacement": float, "tipped": int}
DEFAULTS = {bool: False, int: None, float: None}  # None: null in the JSON, NaN in means


def units(scenes: int, seed_start: int, rows: tuple | None = None) -> list[dict]:
    return [{"row": row, "seed": seed} for seed in range(seed_start, seed_start + scenes)
            for row in select_rows(ROWS, rows)]


def run_unit(unit: dict) -> dict:
    single_threaded()
    variant, kwargs = ROWS[unit["row"]]
    info, steps, wall, _, _ = scripted_episode(CONFIG["env"], variant, unit["seed"],
                                               object_split=CONFIG["object_split"], **kwargs)
    record = {"row": unit["row"], "seed": unit["seed"], "steps": int(steps), "wall": wall,
              "family": target_family(info)}
    for key, kind in METRICS.items():  # an episode cut by the time limit lacks them
        record[key] = kind(info[key]) if key in info else DEFAULTS[kind]
    return record


def render(records: list[dict], units_: list[dict]) -> list[str]:
    pct = lambda values: fmt_mean_se(values, 100, 1, "%")  # noqa: E731
    rows = [row for row in ROWS if any(r["row"] == row for r in records)]
    by_row = {row: [r for r in records if r["row"] == row] for row in rows}

    def line(label, key, fmt, paper="-", subset=None):
        cells = []
        for row in rows:
            got = by_row[row] if subset is None else [r for r in by_row[row] if r[subset]]
            cells.append(fmt([r[key] for r in got]) if got else "-")
        return f"| {label} | {' | '.join(cells)} | {paper} |"

    cm = lambda values: fmt_mean_se(values, 100, 1, "cm")  # noqa: E731
    lines = [
        f"# Full retrieval (paper Table IV, simulation), Retrieve, `{CONFIG['object_split']}` "
        "objects", "",
        "Columns are rows of the benchmark: `ours` is the paper's world (3 objects) and the "
        "scripted method; `ours, ideal` the same method in the paper's idealised world (no "
        "latency, misses or deceleration). The grasp's own causes of failure (its height, its "
        "squeeze, the tips' friction) are isolated in the grasp table (`grasp.md`).", "",
        *table_head("metric", *rows, "paper (sim)"),
        line("overall: target lifted 10 cm for 1 s", "is_success", pct),
        line("localized and identified (paper's overall)", "localized_and_identified", pct,
             "76.8 ± 2.3 %"),
        line("localization", "localized", pct, "91.3 ± 1.7 %"),
        line("center error", "center_error", cm),
        line("identified (the grasped candidate stands for the target)", "identified", pct),
        line("grasp success when identified", "is_success", pct, subset="identified"),
        line("successful taps", "successful_taps", lambda v: fmt_mean_se(v, 1, 1)),
        line("probes", "probes", lambda v: fmt_mean_se(v, 1, 1)),
        line("mean displacement", "displacement", lambda v: fmt_mean_se(v, 100, 2, "cm")),
        line("max displacement", "max_displacement", lambda v: fmt_mean_se(v, 100, 2, "cm")),
        line("objects tipped per episode", "tipped", lambda v: fmt_mean_se(v, 1, 2)),
        line("wall time per retrieval", "wall", lambda v: fmt_mean_se(v, 1, 1, "s")),
        f"| episodes | {' | '.join(scene_count(by_row[row]) for row in rows)} | |", "",
        INTERVALS.replace("scenes", "episodes") + " The metrics are the task's final `info`.",
        "", PAPER_SETUP,
    ]
    if MAIN_ROW in by_row:
        lines += ["", f"Success (target lifted and held) per target family, row \"{MAIN_ROW}\":",
                  "", *family_table(by_row[MAIN_ROW], "success", "episodes")]
    return lines
