"""The grasping phase alone: the scripted caging grasp on Grasp-v1, and why it fails.

The paper reports no table for its grasp; Table IV folds it into the full retrieval. This table
isolates it: one novel `test` object per scene, the hand above its center plus the localizer's
error (``candidate_start``: drawn from the scripted localization's measured errors), one caging
grasp. Each failure gets a measured cause from the episode's final ``info`` (``caged``,
``surface_tilt``, ground truth read for the table only):

- *not caged*: fewer than three tips touched with enough area (the center estimate was off,
  or the object is too small or too wide for the open hand);
- *beyond the friction cone*: caged, but the object's surface under a tip faced upwards more
  than atan(mu) for the tip-object friction mu. A frictional pinch cannot hold such a surface
  whatever its force: the object squirts down and out (a cone, an upturned cup);
- *slipped*: caged on surfaces a pinch could hold, dropped anyway (too little squeeze for the
  weight, a tip on an edge).

Rows: the scripted grasp (level 0, the adaptive squeeze); the high grasp (level 3, tips 4.5 cm
above the table: the ``high_grasp`` policy variant); the firm squeeze ablation
(``grasp_squeeze``); grippy tips; lower friction; the ideal world; and the
clutter and hard scenarios, where object 0 lies among 5 others, touching, in any resting pose
(lying bottles, cups on their side); and the hard scenario with a contact debounce of 2 readings
(``contact_debounce``): its 1 % false contacts per reading otherwise stop closing fingers short.
"""

from __future__ import annotations

import math

from tactofind.bench.ablations import GRASP_SQUEEZE
from tactofind.bench.records import failed, scene_count
from tactofind.bench.runner import scripted_episode, select_rows
from tactofind.bench.stats import INTERVALS, family_table, fmt_mean_se, table_head, table_row
from tactofind.bench.threads import single_threaded
from tactofind_envs.world.settings import tip_object_friction

NAME = "grasp"
CONFIG = {"env": "TactoFind/Grasp-v1", "object_split": "test"}
ROWS = {  # name -> (policy variant, env keywords)
    "ours (level 0)": ("tactofind", {}),
    "high grasp (level 3)": ("high_grasp", {}),
    "firm squeeze (0.36 rad)": ("tactofind", {"grasp_squeeze": GRASP_SQUEEZE}),
    "grippy tips (tip friction 1.0)": ("tactofind", {"tip_friction": 1.0}),
    "mu 0.25": ("tactofind", {"friction": 0.25}),
    "mu 0.1": ("tactofind", {"friction": 0.1}),
    "ideal": ("tactofind", {"scenario": "ideal"}),
}
MAIN_ROW = "ours (level 0)"
DIVERGED = "simulation diverged"  # a PhysicsError: a failure, its row shown when one occurred
CAUSES = ("not caged", "beyond the friction cone", "slipped", DIVERGED)


def units(scenes: int, seed_start: int, rows: tuple | None = None) -> list[dict]:
    return [{"row": row, "seed": seed} for seed in range(seed_start, seed_start + scenes)
            for row in select_rows(ROWS, rows)]


def pair_friction(config) -> float:
    """Tip-object sliding friction of an env's world, from its ``config`` mapping."""
    return tip_object_friction(config["friction"], config["tip_friction"])


def failure_cause(record: dict) -> str | None:
    """None for a success, else one of CAUSES (see the module docstring)."""
    if record["is_success"]:
        return None
    if failed(record):
        return DIVERGED
    if not record["caged"]:
        return "not caged"
    tilt = record["surface_tilt"]
    if tilt is not None and not math.isnan(tilt) and tilt > math.degrees(math.atan(record["mu"])):
        return "beyond the friction cone"
    return "slipped"


def run_unit(unit: dict) -> dict:
    single_threaded()
    variant, kwargs = ROWS[unit["row"]]
    info, steps, wall, env, _ = scripted_episode(CONFIG["env"], variant, unit["seed"],
                                                 object_split=CONFIG["object_split"], **kwargs)
    mu = pair_friction(env.unwrapped.config)
    tilt = float(info["surface_tilt"])
    return {"row": unit["row"], "seed": unit["seed"], "steps": int(steps), "wall": wall,
            "family": info["families"][0], "is_success": bool(info["is_success"]),
            "caged": bool(info["caged"]), "lift": float(info["lift"]),
            "surface_tilt": None if math.isnan(tilt) else tilt, "mu": mu,
            "displacement": float(info["displacement"])}


def render(records: list[dict], units_: list[dict]) -> list[str]:
    rows = [row for row in ROWS if any(r["row"] == row for r in records)]
    by_row = {row: [r for r in records if r["row"] == row] for row in rows}
    pct = lambda values: fmt_mean_se(values, 100, 1, "%")  # noqa: E731

    def line(label, values_of):
        return f"| {label} | {' | '.join(values_of(by_row[row]) for row in rows)} |"

    def cause_share(cause):
        return lambda got: pct([failure_cause(r) == cause for r in got])

    lines = [
        f"# The grasping phase alone, Grasp, `{CONFIG['object_split']}` objects", "",
        "One object per scene, the hand above its center plus an error vector drawn from the "
        "scripted localization's measured errors (`candidate_start`), one scripted caging "
        "grasp; success: lifted 10 cm and held "
        "1 s. The paper has no table for it (Table IV, the full retrieval, includes it). "
        "Causes of failure, as a share of all scenes (module `tactofind.bench.grasp`): "
        "*not caged* (fewer than three tips touched), *beyond the friction cone* (caged on a "
        "surface tilted upwards more than atan(mu): no pinch force can lift it), *slipped* "
        "(caged on holdable surfaces, dropped).",
        "",
        *table_head("metric", *rows),
        line("lifted and held", lambda got: pct([r["is_success"] for r in got])),
        line("caged", lambda got: pct([r["caged"] for r in got])),
        line("tip-object friction mu",
             lambda got: " ".join(sorted({f"{r['mu']:g}" for r in got if not failed(r)}))),
        *(line(f"failed: {cause}", cause_share(cause)) for cause in CAUSES
          if cause != DIVERGED or any(failed(r) for r in records)),
        line("object displacement", lambda got: fmt_mean_se([r["displacement"] for r in got],
                                                           100, 2, "cm")),
        line("episodes", scene_count), "",
        INTERVALS,
    ]
    families = sorted({r["family"] for r in records})
    lines += ["", "Lifted and held per object family (scenes):", "",
              *table_head("family", *rows)]
    for family in families:
        cells = []
        for row in rows:
            got = [r["is_success"] for r in by_row[row] if r["family"] == family]
            cells.append(f"{100 * sum(got) / len(got):.0f} % ({len(got)})" if got else "-")
        lines.append(table_row(family, *cells))
    if MAIN_ROW in by_row:
        main = [{**r, "beyond": failure_cause(r) == "beyond the friction cone"}
                for r in by_row[MAIN_ROW]]
        lines += ["", f"Failures beyond the friction cone per family, row \"{MAIN_ROW}\" (share "
                  "of the family's scenes):", "", *family_table(main, "share", "scenes", "beyond")]
    return lines
