"""`tactofind bench rl`: train SB3 agents on a task and benchmark them against the scripted policy.

    tactofind bench rl --task Localize-v0 --algo maskable_ppo --control primitive --steps 4096 \
        --seeds 3 --eval-episodes 20 --object-set primitives

writes ``<out>/rl_<task>_<control>_<algo>.md`` (table), ``.png`` (learning curve) and ``.json``
(raw evaluation episodes), and TensorBoard logs under ``--log-dir``.
"""

from __future__ import annotations

import shlex
import sys


def add_subcommand(subparsers) -> None:
    from tactofind_policies.rl.harness import ALGOS, CONTROLS, TASKS

    bench = subparsers.add_parser("bench", help="benchmarks: learned vs scripted policies",
                                  description=__doc__.splitlines()[0])
    sub = bench.add_subparsers(dest="bench_command", required=True)
    rl = sub.add_parser("rl", help="train SB3 agents and compare them with the scripted policy")
    rl.add_argument("--task", default="Localize-v0", choices=TASKS + tuple(f"TactoFind/{t}" for t in TASKS))
    rl.add_argument("--algo", default="ppo", choices=ALGOS)
    rl.add_argument("--control", default="primitive", choices=CONTROLS)
    rl.add_argument("--steps", type=int, default=4096, help="env steps per training seed")
    rl.add_argument("--seeds", type=int, default=3, help="training seeds 0..N-1")
    rl.add_argument("--eval-episodes", type=int, default=20,
                    help="seeded evaluation episodes (rounded up to a multiple of --n-envs)")
    rl.add_argument("--n-envs", type=int, default=2, help="SubprocVecEnv workers")
    rl.add_argument("--curve-points", type=int, default=5, help="periodic evaluations (0: none)")
    rl.add_argument("--curve-episodes", type=int, default=6, help="episodes per periodic evaluation")
    rl.add_argument("--object-set", default=None,
                    help="'primitives' (5 quick shapes), a mesh folder, or omit for the mesh set")
    rl.add_argument("--object-split", default=None, choices=("train", "val", "test"))
    rl.add_argument("--num-objects", type=int, default=None)
    rl.add_argument("--max-episode-steps", type=int, default=None)
    rl.add_argument("--out", default="benchmarks/results")
    rl.add_argument("--log-dir", default="runs", help="TensorBoard log folder ('' for none)")
    rl.add_argument("--no-progress", action="store_true")
    rl.set_defaults(func=run_rl)


def run_rl(args) -> int:
    from tactofind_policies.rl.harness import RLConfig, summarize, train_and_evaluate
    from tactofind_policies.rl.plots import plot_learning_curve
    from tactofind_policies.rl.report import write_report

    if args.seeds < 1:
        print("--seeds must be at least 1", file=sys.stderr)
        return 2
    env_kwargs = {}
    if args.object_split:
        env_kwargs["object_split"] = args.object_split
    if args.num_objects:
        env_kwargs["num_objects"] = args.num_objects
    try:
        cfg = RLConfig(task=args.task, algo=args.algo, control=args.control, steps=args.steps,
                       seeds=tuple(range(args.seeds)), eval_episodes=args.eval_episodes,
                       n_envs=args.n_envs, curve_points=args.curve_points,
                       curve_episodes=args.curve_episodes, object_set=args.object_set,
                       max_episode_steps=args.max_episode_steps, env_kwargs=env_kwargs,
                       log_dir=args.log_dir or None, progress=not args.no_progress)
    except ValueError as error:
        print(f"tactofind bench rl: {error}", file=sys.stderr)
        return 2
    results = train_and_evaluate(cfg)
    # The curve is evaluated on the first curve_episodes evaluation seeds: so is the level line.
    scripted = summarize(results["scripted"][: cfg.curve_episodes], ())
    png = f"{cfg.name}.png"
    from pathlib import Path

    plot_learning_curve(results["curves"], scripted, Path(args.out) / png,
                        f"{cfg.task}, {cfg.control} control: {cfg.algo} ({cfg.steps} steps, "
                        f"{len(cfg.seeds)} seeds) vs scripted")
    command = "tactofind bench rl " + _flags(args)
    path = write_report(results, args.out, command, png)
    print(Path(path).read_text())
    return 0


def _flags(args) -> str:
    """The call as flags, rebuilt from the namespace (also when called from a script)."""
    parts = []
    for key, value in sorted(vars(args).items()):
        if key in ("func", "command", "bench_command") or value in (None, False, ""):
            continue
        flag = "--" + key.replace("_", "-")
        parts.append(flag if value is True else f"{flag} {shlex.quote(str(value))}")
    return " ".join(parts)
