"""Learned policies: Stable-Baselines3 agents trained and benchmarked against the scripted ones.

``train_and_evaluate(RLConfig(task=..., algo=..., control=..., steps=...))`` trains one agent per
seed (``train_seed``: one unit per seed, for a process pool or Ray) and scores learned and
scripted policies on the same seeded episodes; ``plot_learning_curve`` draws the curve, and the
application's ``tactofind.bench.rl.write_report`` writes ``benchmarks/results/rl_*.md``.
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
    train_seed,
)
from tactofind_policies.rl.plots import plot_learning_curve

__all__ = ["ALGOS", "CONTROLS", "METRICS", "TASKS", "RLConfig", "evaluate_episodes", "make_env",
           "make_vec", "plot_learning_curve", "train_and_evaluate", "train_seed"]
