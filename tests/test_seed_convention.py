"""Published results use seeds from 1,000,000 up (issue 40, item 5; DESIGN, "Results people
can trust"): every seed of every record in ``benchmarks/results/*.json``. Development
measurements are named below, each with why it is one; nothing else in the folder may use a
lower seed."""

from __future__ import annotations

import json
from pathlib import Path

from tactofind_envs.seeds import EVAL_SEED_START

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
# Development measurements kept beside the published ones, by design (never a table's row):
DEVELOPMENT = {
    "agreement_*.jsonl": "paired scripted episodes of a speed lever, on development seeds",
    "dev_interaction/*": "the paired development episodes behind ablation_causes.md",
    "rl_grasp_primitive_ppo.json": "a 1,024-step smoke run of the RL harness (below the "
                                   "README's 100k-step budget, so no results row)",
}


def seeds_in(value) -> list[int]:
    """Every integer under a ``seed`` or ``seed_start`` key, at any depth."""
    if isinstance(value, dict):
        found = []
        for key, item in value.items():
            if key in ("seed", "seed_start") and isinstance(item, int):
                found.append(item)
            else:
                found += seeds_in(item)
        return found
    if isinstance(value, list):
        return [seed for item in value for seed in seeds_in(item)]
    return []


def is_development(path: Path) -> bool:
    relative = path.relative_to(RESULTS)
    return any(relative.match(pattern) for pattern in DEVELOPMENT)


def test_every_published_record_has_an_evaluation_seed():
    checked = 0
    for path in sorted(RESULTS.glob("*.json")):
        if is_development(path):
            continue
        low = [s for s in seeds_in(json.loads(path.read_text())) if s < EVAL_SEED_START]
        assert not low, f"{path.name}: seeds below {EVAL_SEED_START:,}: {sorted(set(low))[:5]}"
        checked += 1
    assert checked >= 10


def test_the_development_files_are_there_and_are_development():
    for pattern in DEVELOPMENT:
        assert list(RESULTS.glob(pattern)), f"{pattern}: no such file (drop it from DEVELOPMENT)"
    dev = json.loads((RESULTS / "dev_interaction" / "interaction.json").read_text())
    assert max(seeds_in(dev)) < EVAL_SEED_START


def test_learning_curves_evaluate_on_development_seeds(monkeypatch):
    from types import SimpleNamespace

    from tactofind_envs.seeds import CURVE_SEED_START
    from tactofind_policies.rl import callbacks, harness

    used = []
    monkeypatch.setattr(harness, "evaluate_episodes", lambda model, env, n, masked, seed_base: (
        used.append(seed_base) or [{"is_success": True, "return": 1.0, "length": 1}]))
    cfg = SimpleNamespace(curve_episodes=1, algo="ppo", eval_seed_base=EVAL_SEED_START)
    point = callbacks.CurvePoint(cfg, None, [])
    point.model = SimpleNamespace(logger=SimpleNamespace(record=lambda *a: None))
    point.num_timesteps = 0
    point._on_step()
    assert used == [CURVE_SEED_START] and CURVE_SEED_START < EVAL_SEED_START
