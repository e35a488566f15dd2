"""README's "Quick start for RL" runs as written: its Python block, with a tiny budget, trains
MaskablePPO and scores it and the scripted policy with evaluate_policy."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
BUDGET = re.compile(r"^steps, episodes = [\d_]+, \d+(?=\s)", re.M)


def quickstart_code() -> str:
    text = README.read_text()
    section = text.split("## Quick start for RL", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1, "the quick start has exactly one Python block"
    return blocks[0]


def test_quickstart_budget_is_one_line():
    code = quickstart_code()
    assert len(BUDGET.findall(code)) == 1, "the block sets its budget on one line"
    assert "TactoFind/" in code and "MaskablePPO(" in code and "evaluate_policy(" in code


def test_quickstart_runs_with_a_tiny_budget(capsys):
    import torch

    torch.set_num_threads(1)
    code, n = BUDGET.subn("steps, episodes = 64, 1", quickstart_code())
    assert n == 1
    exec(compile(code, str(README), "exec"), {"__name__": "readme_quickstart"})
    lines = capsys.readouterr().out.strip().splitlines()
    scores = {}
    for line in lines:
        match = re.fullmatch(r"(\w+): return (-?\d+\.\d+) \+- (\d+\.\d+) over 1 episodes", line)
        assert match, line
        scores[match[1]] = float(match[2])
    assert set(scores) == {"MaskablePPO", "scripted"}, lines
    # The scripted grid probe localizes the one object: success bonus and a positive return.
    assert scores["scripted"] > 1.0, scores
