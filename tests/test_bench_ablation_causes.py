"""tactofind.bench.ablation_causes: the paired comparisons are computed from the records."""

from __future__ import annotations

import json

from tactofind.bench import ablation_causes


def _record(row, seed, success, displacement=0.01, max_displacement=0.02):
    return {"row": row, "seed": seed, "is_success": success, "displacement": displacement,
            "max_displacement": max_displacement, "commit": "abc1234"}


def test_paired_difference_is_over_the_scenes_both_rows_ran(tmp_path):
    rows = {"ours (moving objects)": {s: _record("ours (moving objects)", s, s % 2 == 0)
                                      for s in range(4)},
            "noisy sensors": {s: _record("noisy sensors", s, True) for s in range(1, 6)}}
    lines = ablation_causes.paired_lines(rows)
    (line,) = [ln for ln in lines if "`noisy sensors`" in ln]
    # seeds 1..3 in both: noisy 3 of 3, ours 1 of 3 (seed 2): +66.7 points
    assert "| 3 |" in line and "100.0 % [43.9, 100.0]" in line and "+66.7" in line


def test_friction_rows_count_failures_that_came_with_a_far_push(tmp_path):
    row = "ours, 3 objects, mu 0.1"
    records = {f"{row}|{s}": _record(row, s, s != 0, max_displacement=0.1 if s < 2 else 0.01)
               for s in range(4)}
    path = tmp_path / "localization.json"
    path.write_text(json.dumps({"table": "localization", "config": {}, "records": records}))
    (line,) = [ln for ln in ablation_causes.friction_lines(path) if ln.startswith(f"| {row}")]
    # 1 failure (seed 0), pushed far; 2 of 4 scenes pushed far; success without: 2 of 2
    assert ("| 4 | 75.0 % [30.1, 95.4] | 50.0 % [15.0, 85.0] | 1 of 1 | 100.0 % [34.2, 100.0] "
            "| 50.0 % [9.5, 90.5] |") in line


def test_the_committed_report_is_the_scripts_output(tmp_path):
    out = tmp_path / "ablation_causes.md"
    assert ablation_causes.main(["--out", str(out)]) == 0
    fresh = [ln for ln in out.read_text().splitlines() if ln.startswith("|")]
    committed = [ln for ln in ablation_causes.OUT.read_text().splitlines() if ln.startswith("|")]
    assert fresh and fresh == committed
