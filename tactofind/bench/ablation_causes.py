"""Why three of the paper's ablations come out the other way here: measured, not guessed.

    python benchmarks/ablation_causes.py [--dev benchmarks/results/dev_interaction]
                                         [--out benchmarks/results/ablation_causes.md]

Reads per-scene records and writes the paired comparisons that isolate each cause:

1. Noisy sensors (paper: identification drops, 69.8 to 54.4 %). Our ``sensor_noise`` only
   delays detection (the detector must clear the threshold by 4 sigma); the paper's noise also
   makes readings wrong. Development episodes of Identify-v0 with each effect alone: the late
   detector (``noisy sensors``) and missed and false readings (``fallible readings``), paired
   with ``ours`` on the same scenes.
2. Static objects (paper: identification rises, 69.8 to 86.2 %). The same taps matched by the
   touch encoder, trained on taps of moving objects, and by the non-learned radial histogram:
   if static objects are harder for both, the matcher's training is not the cause.
3. Low friction in localization (paper: success falls to 17.3 % at mu 0.1). From the
   published per-scene records: how often a failure comes with an object pushed beyond the
   success radius, and how often probing pushes one that far.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tactofind.bench.provenance import RESULTS, provenance
from tactofind.bench.stats import fmt_mean_se, fmt_rate, markdown_table, mean_se, t_half_width
from tactofind_envs.atomic import atomic_write
from tactofind_envs.metrics import SUCCESS_RADIUS

DEV = RESULTS / "dev_interaction"
OUT = RESULTS / "ablation_causes.md"
OURS = "ours (moving objects)"
PAIRS = (  # (row, what it isolates), each paired with OURS or with the given base row
    ("noisy sensors", OURS, "late detection only (sensor_noise 1 N: 4 N to register)"),
    ("fallible readings (5 % missed, 1 % false)", OURS, "wrong readings only, no delay"),
    ("ours (static objects)", OURS, "static objects, touch encoder"),
    ("radial histogram (static objects)", "radial histogram (moving objects)",
     "static objects, radial histogram"),
    ("radial histogram (moving objects)", OURS, "the matcher: histogram instead of encoder"),
)
FRICTION_ROWS = ("ours, 3 objects (mu 0.5)", "ours, 3 objects, mu 0.25", "ours, 3 objects, mu 0.1")


def _records(path: Path) -> dict[str, dict[int, dict]]:
    rows: dict[str, dict[int, dict]] = {}
    for record in json.loads(path.read_text())["records"].values():
        rows.setdefault(record["row"], {})[record["seed"]] = record
    return rows


def paired_lines(rows: dict[str, dict[int, dict]]) -> list[str]:
    """Accuracy of each isolating row against its base, paired on the scenes both ran."""
    table = []
    for row, base, what in PAIRS:
        if row not in rows or base not in rows:
            continue
        seeds = sorted(set(rows[row]) & set(rows[base]))
        got = np.array([rows[row][s]["is_success"] for s in seeds], float)
        ref = np.array([rows[base][s]["is_success"] for s in seeds], float)
        diff, _ = mean_se(got - ref)
        table.append((what, f"`{row}`", f"`{base}`", len(seeds),
                      fmt_rate(list(got.astype(bool))), fmt_rate(list(ref.astype(bool))),
                      f"{100 * diff:+.1f} ± {100 * t_half_width(got - ref):.1f}",
                      fmt_mean_se([rows[row][s]["displacement"] for s in seeds], 100, 2, "cm")))
    return markdown_table(("isolates", "row", "against", "scenes", "accuracy", "base accuracy",
                           "paired difference (points)", "displacement"), table)


def friction_lines(path: Path) -> list[str]:
    """Localization failures against pushes beyond the success radius, per friction row."""
    rows = _records(path)
    table = []
    for row in FRICTION_ROWS:
        if row not in rows:
            continue
        recs = list(rows[row].values())
        success = np.array([r["is_success"] for r in recs], bool)
        far = np.array([r["max_displacement"] > SUCCESS_RADIUS for r in recs], bool)
        table.append((row, len(recs), fmt_rate(list(success)), fmt_rate(list(far)),
                      f"{int((~success & far).sum())} of {int((~success).sum())}",
                      fmt_rate(list(success[~far])) if (~far).any() else "-",
                      fmt_rate(list(success[far])) if far.any() else "-",
                      fmt_mean_se([r["displacement"] for r in recs], 100, 2, "cm")))
    return markdown_table(("row", "scenes", "success", "an object pushed > 7.5 cm",
                           "failures with such a push", "success without one",
                           "success with one", "displacement"), table)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dev", type=Path, default=DEV,
                        help="folder of the development interaction run (interaction.json)")
    parser.add_argument("--localization", type=Path, default=RESULTS / "localization.json")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    dev = _records(args.dev / "interaction.json")
    seeds = sorted({s for row in dev.values() for s in row})
    commits = sorted({r.get("commit", "?") for row in dev.values() for r in row.values()})
    dev_folder = args.dev.resolve().relative_to(Path.cwd().resolve()) \
        if args.dev.resolve().is_relative_to(Path.cwd().resolve()) else args.dev
    lines = ["# The reversed ablations: what causes them", "",
             "Written by `benchmarks/ablation_causes.py` (`tactofind.bench.ablation_causes`) "
             "from per-scene records; accuracies are Identify-v0's (5 `val` candidates), paired "
             "on the same scenes.", "",
             f"## Identification (development seeds {seeds[0]}..{seeds[-1]}, records measured at "
             f"{', '.join(commits)}; `{dev_folder}`)", "",
             *paired_lines(dev), "",
             "- **Noisy sensors.** Our `sensor_noise` makes the detector late (it must clear the "
             "threshold by 4 sigma) but almost never wrong; the paper's noise made readings "
             "wrong. Each effect alone: late detection pushes objects further and does not lower "
             "accuracy, wrong readings (missed and false frames) lower it: the paper's direction. "
             "The published `noisy sensors` row measures late detection only.",
             "- **Static objects.** With both matchers static objects are about as hard as "
             "moving ones here: the encoder's training on moving objects is not what holds them "
             "back, and in this world moving objects are not much harder, because probes and "
             "taps barely move them (the displacement column). The paper's gain for static "
             "objects (69.8 to 86.2 %) needs objects that taps push about; ours are pushed about "
             "a centimetre.", "",
             "## Localization at low friction (the published records, seeds from 1,000,000)", "",
             *friction_lines(args.localization), "",
             "- **Low friction.** A scene fails almost only when probing pushed an object beyond "
             "the 7.5 cm success radius, and succeeds almost always otherwise, at every "
             "friction. Lower friction makes such pushes more frequent, but a guarded probe stops "
             "within its overtravel budget, so even at mu 0.1 most scenes keep every object "
             "within the radius. The paper's collapse to 17.3 % would need such a push in most "
             "scenes: its probes pushed objects further than ours do.", ""]
    lines += provenance(f"{seeds[0]}..{seeds[-1]} (identification); the localization table's",
                        time.perf_counter() - start, "none (reads records)")
    atomic_write(args.out, "\n".join(lines) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
