"""Tables II, V and VI of the paper: interaction strategies for identification, in the env (moving
objects: Table II; static: Table V; friction: Table VI).

Each row runs Identify-v1 episodes (5 candidates from the novel ``test`` split, the published
one) with a scripted tapping variant and records identification success (the default matcher:
the shipped touch encoder, else the radial-histogram baseline), successful taps (contact points
recorded over all five candidates) and the mean object displacement.
"""

from __future__ import annotations

from tactofind.bench.runner import scripted_episode, select_rows, target_family
from tactofind.bench.stats import INTERVALS, PAPER_SETUP, family_table, row_lines, table_head

NAME = "interaction"
NOISY_SIGMA = 1.0  # N, sensor_noise of the noisy-sensors row
CONFIG = {"env": "TactoFind/Identify-v1", "object_split": "test", "noisy_sigma": NOISY_SIGMA}
ROWS = {  # name -> (policy variant, env kwargs)
    "ours (moving objects)": ("tactofind", {}),
    "no relocalization": ("no_relocalization", {}),
    "noisy sensors": ("tactofind", {"sensor_noise": NOISY_SIGMA}),
    "ours (static objects)": ("tactofind", {"static_objects": True}),
    "ours, mu 0.25": ("tactofind", {"friction": 0.25}),
    "ours, mu 0.1": ("tactofind", {"friction": 0.1}),
    # the paper's idealised world (no latency, misses or deceleration): the world's share of
    # the gap between ours and the paper's figures
    "ours, ideal": ("tactofind", {"scenario": "ideal"}),
    # fallible readings without late detection (the hard scenario's rates per frame and tip):
    # isolates the paper's kind of sensor noise from our sensor_noise, which only delays
    # detection (the detector must clear the threshold by NOISE_MARGIN_SIGMAS sigma)
    "fallible readings (5 % missed, 1 % false)": (
        "tactofind", {"contact_miss_rate": 0.05, "false_contact_rate": 0.01}),
    # the same taps matched by the radial-histogram baseline instead of the touch encoder
    # (trained on taps of moving objects): isolates the matcher from the interaction
    "radial histogram (moving objects)": ("geometric", {}),
    "radial histogram (static objects)": ("geometric", {"static_objects": True}),
}
PAPER = {  # accuracy (5 objects, val), successful taps
    "ours (moving objects)": "69.8 ± 1.2 % | 228.4 ± 0.7",
    "no relocalization": "58.5 ± 1.4 % | 157.1 ± 0.8",
    "noisy sensors": "54.4 ± 1.4 % | 183.8 ± 0.7",
    "ours (static objects)": "86.2 ± 0.9 % | 235.4 ± 1.2",
    "ours, mu 0.25": "65.3 ± 1.3 % | -",  # Table VI
    "ours, mu 0.1": "53.8 ± 1.4 % | -",
}


MAIN_ROW = "ours (moving objects)"  # the per-family breakdown is of this row
COLUMNS = (("is_success", 100, 1, "%"), ("successful_taps", 1, 1, ""), ("displacement", 100, 2, "cm"),
           ("max_displacement", 100, 2, "cm"), ("tipped", 1, 2, ""))


def units(scenes: int, seed_start: int, rows: tuple | None = None) -> list[dict]:
    return [{"row": row, "seed": seed} for seed in range(seed_start, seed_start + scenes)
            for row in select_rows(ROWS, rows)]


def run_unit(unit: dict) -> dict:
    variant, kwargs = ROWS[unit["row"]]
    info, steps, wall, _, policy = scripted_episode(CONFIG["env"], variant, unit["seed"],
                                                    object_split=CONFIG["object_split"], **kwargs)
    return {"row": unit["row"], "seed": unit["seed"], "is_success": bool(info["is_success"]),
            "successful_taps": int(info["successful_taps"]),
            "displacement": float(info["displacement"]),
            "max_displacement": float(info["max_displacement"]), "tipped": int(info["tipped"]),
            "family": target_family(info), "steps": int(steps),
            "matcher": type(policy.matcher).__name__, "wall": wall}


def render(records: list[dict], units_: list[dict]) -> list[str]:
    matchers = sorted({r["matcher"] for r in records})
    lines = [f"# Interaction strategies (paper Tables II, V and VI), Identify, "
             f"`{CONFIG['object_split']}` split", "",
             f"Identification by `{', '.join(matchers)}`; 5 candidates per episode; "
             f"noisy sensors: sensor_noise={NOISY_SIGMA} N.", "",
             "The default scenario (`assumed-real`) unless the row names another.", "",
             *table_head("method", "accuracy", "successful taps", "displacement",
                         "max displacement", "tipped", "episodes", "wall s/episode",
                         "paper (accuracy, taps)")]
    lines += row_lines(records, ROWS, COLUMNS, PAPER)
    lines += ["", INTERVALS.replace("scenes", "episodes") + " Successful taps: fingertip contacts "
              "recorded on the candidates.", "", PAPER_SETUP, "",
              "Where a row's direction differs from the paper's (noisy sensors help, static "
              "objects do not), the measured cause is in `ablation_causes.md`: our "
              "`sensor_noise` only delays detection, and taps barely move objects here."]
    main = [r for r in records if r["row"] == MAIN_ROW]
    if main:
        lines += ["", f"Accuracy per target family, row \"{MAIN_ROW}\":", "",
                  *family_table(main, "accuracy", "episodes")]
    return lines
