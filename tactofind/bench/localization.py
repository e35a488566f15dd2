"""Tables I and VI of the paper: localization success, center error and displacement.

Rows: grid probing + K-means (ours) and the particle-filter baseline with 1 and 3 objects
(Table I), and ours at friction 0.5 / 0.25 / 0.1 (Table VI), on Localize-v1 with objects of the
novel ``test`` split. Every row runs the same seeds.
"""

from __future__ import annotations

import numpy as np

from tactofind.bench.runner import scripted_episode, select_rows
from tactofind.bench.stats import INTERVALS, PAPER_SETUP, fmt_mean_se, row_lines, table_head, table_row

NAME = "localization"
CONFIG = {"env": "TactoFind/Localize-v1", "object_split": "test"}
PAPER = {  # Tables I and VI of the paper (simulation): success, error, displacement
    "ours, 1 object": "99.2 ± 0.2 % | 3.2 ± 0.1 cm | 1.8 ± 0.1 cm",
    "particle filter, 1 object": "94.6 ± 0.6 % | 4.5 ± 0.3 cm | 1.5 ± 0.1 cm",
    "ours, 3 objects (mu 0.5)": "91.3 ± 1.7 % | 3.6 ± 0.2 cm | 1.7 ± 0.1 cm",
    "particle filter, 3 objects": "52.8 ± 1.4 % | 6.4 ± 0.1 cm | 2.4 ± 0.1 cm",
    "ours, 3 objects, mu 0.25": "82.6 ± 1.8 % | - | -",
    "ours, 3 objects, mu 0.1": "17.3 ± 1.7 % | - | -",
}
ROWS = {  # name -> (num_objects, friction, policy variant, other env keywords)
    "ours, 1 object": (1, 0.5, "tactofind", {}),
    "ours, 3 objects (mu 0.5)": (3, 0.5, "tactofind", {}),
    "particle filter, 1 object": (1, 0.5, "particle_filter", {}),
    "particle filter, 3 objects": (3, 0.5, "particle_filter", {}),
    "ours, 3 objects, mu 0.25": (3, 0.25, "tactofind", {}),
    "ours, 3 objects, mu 0.1": (3, 0.1, "tactofind", {}),
    # objects that cannot move, and the paper's idealised world: what pushing and the world
    # take from the paper's figures
    "ours, 3 objects, static": (3, 0.5, "tactofind", {"static_objects": True}),
    "ours, 3 objects, ideal": (3, 0.5, "tactofind", {"scenario": "ideal"}),
}
MAIN_ROW = "ours, 3 objects (mu 0.5)"  # the per-family breakdown is of this row
COLUMNS = (("is_success", 100, 1, "%"), ("success_3cm", 100, 1, "%"), ("center_error", 100, 1, "cm"),
           ("displacement", 100, 2, "cm"), ("max_displacement", 100, 2, "cm"), ("tipped", 1, 2, ""),
           ("probes", 1, 1, ""))


def units(scenes: int, seed_start: int, rows: tuple | None = None) -> list[dict]:
    """Rows interleaved seed by seed, so a partial run covers every row."""
    return [{"row": row, "seed": seed} for seed in range(seed_start, seed_start + scenes)
            for row in select_rows(ROWS, rows)]


def run_unit(unit: dict) -> dict:
    from tactofind_envs.metrics import localization_metrics

    num_objects, friction, variant, extra = ROWS[unit["row"]]
    info, steps, wall, _, policy = scripted_episode(
        CONFIG["env"], variant, unit["seed"], num_objects=num_objects, friction=friction,
        object_split=CONFIG["object_split"], **extra)
    if variant == "particle_filter":  # the filter answers with its own estimate
        truth = np.c_[info["true_centers"], np.zeros(num_objects)]
        info = {**info, **localization_metrics(policy.estimate(), truth)}
    truth = np.asarray(info["true_centers"])
    predicted = np.asarray(info["predicted_centers"]) if variant != "particle_filter" else policy.estimate()
    per_object = object_errors(predicted, truth)
    return {"row": unit["row"], "seed": unit["seed"], "is_success": bool(info["is_success"]),
            "success_3cm": bool(info["success_3cm"]),
            "center_error": float(info["center_error"]),
            "displacement": float(info["displacement"]),
            "max_displacement": float(info["max_displacement"]), "tipped": int(info["tipped"]),
            "probes": int(info["probes"]), "families": list(info["families"]),
            "estimated_num_objects": int(info.get("estimated_num_objects", num_objects)),
            "object_errors": per_object, "steps": int(steps), "wall": wall}


def object_errors(predicted: np.ndarray, truth: np.ndarray) -> list[float]:
    """Each true object's distance to its matched prediction (inf when left unmatched), m."""
    from scipy.optimize import linear_sum_assignment

    cost = np.linalg.norm(truth[:, None, :2] - predicted[None, :, :2], axis=2)
    rows, cols = linear_sum_assignment(cost)
    errors = np.full(len(truth), np.inf)
    errors[rows] = cost[rows, cols]
    return [float(e) for e in errors]


def render(records: list[dict], units_: list[dict]) -> list[str]:
    lines = ["# Localization (paper Tables I and VI), Localize, novel `test` objects", "",
             "The default scenario (`assumed-real`) unless the row names another.", "",
             "| method | success | success 3 cm | center error | displacement | max displacement "
             "| tipped / scene | probes | scenes | wall s/scene | paper (success, error, displacement) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += row_lines(records, ROWS, COLUMNS, PAPER)
    lines += ["", INTERVALS + " Success: every true center matched "
              "one-to-one within 7.5 cm (`tactofind_envs.metrics.SUCCESS_RADIUS`). "
              "Displacement: mean horizontal motion of the objects; tipped: objects whose up "
              "axis turned more than 30 degrees.", "", PAPER_SETUP, "",
              "At mu 0.1 success does not collapse as in the paper: a scene fails almost only "
              "when a probe pushed an object beyond the success radius, which ours do in a third "
              "of the scenes (measured in `ablation_causes.md`)."]
    lines += hidden_k_lines(records)
    lines += family_table([r for r in records if r["row"] == MAIN_ROW], MAIN_ROW)
    return lines


def hidden_k_lines(records: list[dict]) -> list[str]:
    """For the rows whose scenario hides K: how often the answered K was the true one."""
    lines = []
    for row, (num_objects, _, _, extra) in ROWS.items():
        got = [r for r in records if r["row"] == row and "estimated_num_objects" in r]
        if not got or extra.get("scenario") not in ("clutter", "hard"):
            continue
        answered = [r["estimated_num_objects"] for r in got]
        exact = [k == num_objects for k in answered]
        lines.append(f"- {row}: K answered {fmt_mean_se(answered, 1, 2)} (true {num_objects}); "
                     f"exactly in {fmt_mean_se(exact, 100, 1, '%')} of {len(got)} scenes.")
    return ["", "K hidden (the policy answers it, `tactofind_policies.localization."
            "estimate_num_objects`):", "", *lines] if lines else []


def family_table(records: list[dict], row: str) -> list[str]:
    """Per object family: the share of its objects whose center was found within 7.5 cm."""
    from tactofind_envs.metrics import SUCCESS_RADIUS

    found: dict[str, list[bool]] = {}
    for record in records:
        for family, error in zip(record["families"], record["object_errors"], strict=True):
            found.setdefault(family, []).append(error <= SUCCESS_RADIUS)
    if not found:
        return []
    lines = ["", f"Per object family, row \"{row}\": objects found within 7.5 cm.", "",
             *table_head("family", "found", "objects")]
    for family in sorted(found):
        lines.append(table_row(family, fmt_mean_se(found[family], 100, 1, "%"), len(found[family])))
    return lines
