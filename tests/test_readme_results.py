"""tactofind.bench.readme_results: RL reports measured with an earlier touch encoder are marked."""

from __future__ import annotations

import json

import pytest

from tactofind.bench import readme_results
from tactofind.bench.provenance import RESULTS


def _report(script, tmp_path, commit: str, similarity: str = "encoder"):
    """An Identify-v0 report (the published one's records) stamped as measured at ``commit``."""
    source = RESULTS / "rl_identify_primitive_maskable_ppo_keep_clone"
    data = json.loads(source.with_suffix(".json").read_text())
    data["config"]["similarity"] = similarity
    (tmp_path / "rl_a.json").write_text(json.dumps(data))
    (tmp_path / "rl_a.md").write_text(f"# report\n\n- commit: {commit}\n")
    (line,) = script.rl_lines(tmp_path)[3:]
    return line


def test_a_report_measured_before_the_encoder_changed_is_marked_stale(tmp_path):
    script = readme_results
    if not script.measured_before("a18fc55", "cf24138"):
        pytest.skip("needs the project's git history (a shallow clone lacks it)")
    assert not script.measured_before("cf24138", "cf24138")
    assert not script.measured_before("cf24138", "a18fc55")
    assert not script.measured_before("0000000", "cf24138")
    since = script.encoder_since()
    assert "**stale**" in _report(script, tmp_path, "a18fc55")  # before cf24138's encoder
    assert "**stale**" not in _report(script, tmp_path, since)
    assert "**stale**" not in _report(script, tmp_path, "a18fc55", similarity="histogram")


def test_an_identify_report_measured_before_the_order_fix_is_marked(tmp_path):
    script = readme_results
    if not script.measured_before("a18fc55", script.ORDER_FIX):
        pytest.skip("needs the project's git history (a shallow clone lacks it)")
    assert "before the order fix" in _report(script, tmp_path, "a18fc55")
    assert "before the order fix" not in _report(script, tmp_path, script.ORDER_FIX)
