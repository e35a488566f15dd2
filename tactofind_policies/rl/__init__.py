"""Learned policies: Stable-Baselines3 agents trained and benchmarked against the scripted ones.

``train_and_evaluate(RLConfig(task=..., algo=..., control=..., steps=...))`` trains one agent per
seed and scores learned and scripted policies on the same seeded episodes; ``write_report`` and
``plot_learning_curve`` turn the result into ``benchmarks/results/rl_*.md`` and ``rl_*.png``.
"""

from tactofind_policies.rl.harness import (
    ALGOS,
    CONTROLS,
    METRICS,
    TASKS,
    RLConfig,
    evaluate_episodes,
    make_env,
    make_vec,
    train_and_evaluate,
)
from tactofind_policies.rl.plots import plot_learning_curve
from tactofind_policies.rl.report import write_report

__all__ = ["ALGOS", "CONTROLS", "METRICS", "TASKS", "RLConfig", "evaluate_episodes", "make_env",
           "make_vec", "plot_learning_curve", "train_and_evaluate", "write_report"]
