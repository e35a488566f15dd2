"""`tactofind bench tables|rl`: the paper's tables and learned-vs-scripted RL benchmarks.

    tactofind bench tables [--only NAME ...] [--scenes N] [--seed-start S]
                           [--backend local|ray] [--address A] [--workers W] [--out DIR]
    tactofind bench replay [--only NAME ...] [--records DIR] [--per-row N] [--report PATH]
    tactofind bench rl --task Localize-v0 --algo maskable_ppo --control primitive --steps 4096 \
        --seeds 3 --eval-episodes 20 --object-set primitives [--backend ray]

``tables`` writes ``DIR/NAME.md`` and the per-scene records ``DIR/NAME.json`` for each NAME
among localization, interaction, encoder, retrieval, grasp; a rerun resumes from the records already
written. ``rl`` trains one agent per training seed (one job unit, hence one Ray task, per seed)
and writes ``<out>/rl_<task>_<control>_<algo>.md`` (table), ``.png`` (learning curve) and
``.json`` (raw evaluation episodes). ``replay`` re-runs a few recorded scenes of every row of
``DIR/NAME.json`` at the checked-out commit and reports which rows still hold
(``tactofind.bench.replay``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import shlex
import sys
from pathlib import Path

from tactofind.jobs import add_backend_arguments, make_pool, pool_from_args

TABLES = ("localization", "interaction", "encoder", "retrieval", "grasp")
PUBLISHED_SEED_START = 1_000_000  # published tables use seeds from 1,000,000 up (development below)


def table_module(name: str):
    from tactofind.bench import encoder, grasp, interaction, localization, retrieval

    return {"localization": localization, "interaction": interaction, "encoder": encoder,
            "retrieval": retrieval, "grasp": grasp}[name]


def add_subcommand(subparsers) -> None:
    from tactofind_policies.rl.harness import ALGOS, CONTROLS, TASKS

    bench = subparsers.add_parser("bench", help="benchmarks: the paper's tables, learned vs scripted",
                                  description=__doc__.splitlines()[0])
    sub = bench.add_subparsers(dest="bench_command", required=True)

    tables = sub.add_parser("tables", help="the paper's tables, with per-scene records")
    tables.add_argument("--only", nargs="+", default=list(TABLES), choices=TABLES, metavar="NAME",
                        help=f"tables to run (default: all of {', '.join(TABLES)})")
    tables.add_argument("--scenes", type=int, default=200, help="scenes (episodes, trials) per row")
    tables.add_argument("--seed-start", type=int, default=PUBLISHED_SEED_START,
                        help="first seed (default 1,000,000: published tables; tune below it)")
    tables.add_argument("--out", default="benchmarks/results", help="folder for NAME.md/NAME.json")
    tables.add_argument("--rows", nargs="+", default=None,
                        help="a subset of the table's rows (every table: localization, "
                             "interaction, encoder, retrieval, grasp)")
    tables.add_argument("--weights", action="append", default=[], metavar="NAME=PATH",
                        help="encoder only: extra encoder weights scored beside the shipped ones")
    tables.add_argument("--fresh", action="store_true", help="ignore records already written")
    tables.add_argument("--render-only", nargs="*", default=None, metavar="DIR",
                        help="run nothing: write NAME.md from the records in --out (and in "
                             "these other output folders)")
    tables.add_argument("--measured-at", default=None, metavar="COMMIT",
                        help="with --render-only: the commit the records were measured at")
    tables.add_argument("--no-progress", action="store_true")
    add_backend_arguments(tables)
    tables.set_defaults(func=run_tables)

    replay = sub.add_parser("replay", help="re-run recorded scenes: do the tables' rows still hold?")
    replay.add_argument("--only", nargs="+", default=list(TABLES), choices=TABLES, metavar="NAME",
                        help=f"tables to check (default: all of {', '.join(TABLES)})")
    replay.add_argument("--records", default="benchmarks/results",
                        help="folder of the NAME.json records to replay")
    replay.add_argument("--per-row", type=int, default=2, help="recorded scenes re-run per row")
    replay.add_argument("--report", default=None, metavar="PATH",
                        help="write the markdown report here (default: print it)")
    add_backend_arguments(replay)
    replay.set_defaults(func=run_replay)

    rl = sub.add_parser("rl", help="train SB3 agents and compare them with the scripted policy")
    rl.add_argument("--task", default="Localize-v0", choices=TASKS + tuple(f"TactoFind/{t}" for t in TASKS))
    rl.add_argument("--algo", default="ppo", choices=ALGOS)
    rl.add_argument("--control", default="primitive", choices=CONTROLS)
    rl.add_argument("--steps", type=int, default=4096, help="env steps per training seed")
    rl.add_argument("--seeds", type=int, default=3, help="training seeds 0..N-1")
    rl.add_argument("--eval-episodes", type=int, default=20,
                    help="seeded evaluation episodes (rounded up to a multiple of --n-envs)")
    rl.add_argument("--n-envs", type=int, default=2, help="SubprocVecEnv workers per seed")
    rl.add_argument("--vec-env", default="subproc", choices=("subproc", "dummy"),
                    help="envs in worker processes, or all in the training process (fast twin)")
    rl.add_argument("--curve-points", type=int, default=5, help="periodic evaluations (0: none)")
    rl.add_argument("--curve-episodes", type=int, default=6, help="episodes per periodic evaluation")
    rl.add_argument("--object-set", default=None,
                    help="'primitives' (5 quick shapes), a mesh folder, or omit for the mesh set")
    rl.add_argument("--object-split", default=None, choices=("train", "val", "test"))
    rl.add_argument("--num-objects", type=int, default=None)
    rl.add_argument("--max-episode-steps", type=int, default=None)
    rl.add_argument("--fidelity", default="physics", choices=("physics", "kinematic"),
                    help="the world agents train in (kinematic: the fast twin)")
    rl.add_argument("--eval-fidelity", default="physics", choices=("physics", "kinematic"),
                    help="the world learned and scripted policies are evaluated in")
    rl.add_argument("--hyperparams", default=None, metavar="JSON",
                    help="algorithm settings over the defaults, e.g. '{\"n_epochs\": 10}'")
    rl.add_argument("--checkpoint-every", type=int, default=50_000,
                    help="env steps between checkpoints in --log-dir (a rerun resumes; 0: none)")
    rl.add_argument("--eval-seed-start", type=int, default=PUBLISHED_SEED_START,
                    help="evaluation episode i is the reset with this seed + i")
    rl.add_argument("--similarity", default="histogram", choices=("histogram", "encoder"),
                    help="matcher of the candidate_similarity feature (Identify, Retrieve)")
    rl.add_argument("--actions", default="env", choices=("env", "candidate"),
                    help="candidate: Identify-v0 agents choose which candidate to tap and when "
                         "to declare, the paper's rule picks the level (rl.candidate_tapping)")
    rl.add_argument("--warm-start", type=int, default=0, metavar="EPISODES",
                    help="clone the scripted method on this many demonstration episodes "
                         "before RL (rl.warm_start): Identify-v0 with --actions candidate, "
                         "Retrieve-v0 (maskable_ppo), joint-control Grasp-v0 (ppo)")
    rl.add_argument("--keep-clone", type=float, default=0.0, metavar="WEIGHT",
                    help="with --warm-start: keep cloning the demonstrations during RL at this "
                         "weight x the learning rate, halving every 200k steps (rl.warm_start)")
    rl.add_argument("--env-kwargs", default=None, metavar="JSON",
                    help="env keywords for training and evaluation, e.g. "
                         "'{\"success_reward\": 2.0}' (the scripted reference gets them too)")
    rl.add_argument("--ship", action="store_true",
                    help="copy training seed 0's agent to tactofind_policies/agents/")
    rl.add_argument("--out", default="benchmarks/results")
    rl.add_argument("--log-dir", default="runs", help="TensorBoard log folder ('' for none)")
    rl.add_argument("--no-progress", action="store_true")
    add_backend_arguments(rl, workers_default=1)
    rl.set_defaults(func=run_rl)
    _give_pools_to_encoder_data(subparsers)


def _give_pools_to_encoder_data(subparsers) -> None:
    """`tactofind encoder data` is the library's parser (it may not import this package): hand
    it ``tactofind.jobs.make_pool`` so that its --backend ray works from the command line."""
    encoder = subparsers.choices.get("encoder")
    for action in getattr(encoder, "_actions", ()):
        if isinstance(action, argparse._SubParsersAction) and "data" in action.choices:
            action.choices["data"].set_defaults(make_pool=make_pool)


def run_tables(args) -> int:
    from tactofind.bench.runner import run_table

    if args.scenes < 1:
        print("--scenes must be at least 1", file=sys.stderr)
        return 2
    weights = dict(item.partition("=")[::2] for item in args.weights)
    if args.render_only is not None:
        from tactofind.bench.runner import render_table

        for name in args.only:
            options = {"weights": weights} if name == "encoder" and weights else {}
            path = render_table(table_module(name), args.out, tuple(args.render_only),
                                args.measured_at, **options)
            print(f"{name}: -> {path}")
        return 0
    with pool_from_args(args) as pool:
        for name in args.only:
            options = {}
            if args.rows and "rows" in inspect.signature(table_module(name).units).parameters:
                options["rows"] = tuple(args.rows)
            if name == "encoder" and weights:
                options["weights"] = weights
            result = run_table(table_module(name), args.scenes, args.seed_start, pool, args.out,
                               progress=not args.no_progress, fresh=args.fresh, **options)
            print(f"{name}: {result['ran']} scenes run, {len(result['records'])} records, "
                  f"{result['wall']:.0f} s -> {result['markdown']}", flush=True)
    return 0


def run_replay(args) -> int:
    import time

    from tactofind.bench.provenance import provenance
    from tactofind.bench.replay import render, replay_table
    from tactofind_envs.atomic import atomic_write

    if args.per_row < 1:
        print("--per-row must be at least 1", file=sys.stderr)
        return 2
    paths = {name: Path(args.records) / f"{name}.json" for name in args.only}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        print(f"no records to replay: {', '.join(missing)} not found", file=sys.stderr)
        return 2
    start = time.perf_counter()
    try:
        with pool_from_args(args) as pool:
            results = {name: replay_table(table_module(name), path, args.per_row, pool)
                       for name, path in paths.items()}
            workers = pool.describe()
    except ValueError as error:  # records of another version of the table
        print(error, file=sys.stderr)
        return 2
    lines = ["# Do the published records hold at this commit?", "",
             f"Up to {args.per_row} recorded scenes per row re-run at this commit "
             "(`tactofind.bench.replay`), their recorded fields compared (timing aside). A "
             "change that touches most scenes shows; one that touches few (such as a new "
             "encoder) can pass unseen, so rows whose inputs changed are re-measured whatever "
             "their replays say.", "", *render(results), "",
             *provenance(f"the recorded seeds of {args.records}", time.perf_counter() - start,
                         workers)]
    text = "\n".join(lines) + "\n"
    if args.report:
        atomic_write(Path(args.report), text)
        print(f"replay: -> {args.report}")
    else:
        print(text, end="")
    return 0


def run_rl(args) -> int:
    from tactofind.bench.rl import write_report
    from tactofind_policies.rl.harness import RLConfig, summarize, train_and_evaluate
    from tactofind_policies.rl.plots import plot_learning_curve

    if args.seeds < 1:
        print("--seeds must be at least 1", file=sys.stderr)
        return 2
    env_kwargs = {}
    if args.object_split:
        env_kwargs["object_split"] = args.object_split
    if args.num_objects:
        env_kwargs["num_objects"] = args.num_objects
    try:
        hyperparams = _json_object("--hyperparams", args.hyperparams)
        env_kwargs.update(_json_object("--env-kwargs", args.env_kwargs))
    except ValueError as error:
        print(f"tactofind bench rl: {error}", file=sys.stderr)
        return 2
    try:
        cfg = RLConfig(task=args.task, algo=args.algo, control=args.control, steps=args.steps,
                       seeds=tuple(range(args.seeds)), eval_episodes=args.eval_episodes,
                       n_envs=args.n_envs, vec_env=args.vec_env, curve_points=args.curve_points,
                       curve_episodes=args.curve_episodes, object_set=args.object_set,
                       max_episode_steps=args.max_episode_steps, env_kwargs=env_kwargs,
                       fidelity=args.fidelity, eval_fidelity=args.eval_fidelity,
                       eval_seed_base=args.eval_seed_start, hyperparams=hyperparams,
                       checkpoint_every=args.checkpoint_every, similarity=args.similarity,
                       actions=args.actions, warm_start=args.warm_start,
                       keep_clone=args.keep_clone,
                       log_dir=args.log_dir or None, progress=not args.no_progress)
        check_env_kwargs(cfg)
    except (TypeError, ValueError) as error:
        print(f"tactofind bench rl: {error}", file=sys.stderr)
        return 2
    with pool_from_args(args) as pool:
        results = train_and_evaluate(cfg, map_fn=pool.imap_unordered)
        workers = pool.describe()
    # The curve is evaluated on the first curve_episodes evaluation seeds: so is the level line.
    scripted = summarize(results["scripted"][: cfg.curve_episodes], ())
    png = f"{cfg.name}.png"
    plot_learning_curve(results["curves"], scripted, Path(args.out) / png,
                        f"{cfg.task}, {cfg.control} control: {cfg.algo} ({cfg.steps} steps, "
                        f"{len(cfg.seeds)} seeds) vs scripted")
    path = write_report(results, args.out, rl_provenance(results, args, workers), png)
    print(Path(path).read_text())
    if args.ship:
        from tactofind.bench.provenance import commit
        from tactofind_policies.learned import ship_agent

        shipped = ship_agent(results, measured_at=commit())
        print(f"shipped {shipped} ({shipped.stat().st_size / 1e6:.2f} MB)")
    return 0


def check_env_kwargs(cfg) -> None:
    """Build the task once with the run's env keywords, so a bad one stops the command now
    with the env's own message, not a worker process an hour later."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401

    kwargs = dict(cfg.env_kwargs)
    if cfg.object_set is not None:
        kwargs["object_set"] = cfg.object_set
    try:
        gym.make(cfg.env_id, control=cfg.control, **kwargs).close()
    except TypeError as error:
        raise TypeError(f"--env-kwargs: {error}") from None


def _json_object(flag: str, text: str | None) -> dict:
    """A flag's JSON object ({} when not given); ValueError naming the flag otherwise."""
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"{flag} is not valid JSON ({error})") from None
    if not isinstance(value, dict):
        raise ValueError(f"{flag} must be a JSON object, got {text!r}")
    return value


def rl_provenance(results: dict, args, workers: str) -> list[str]:
    from tactofind.bench.provenance import provenance
    from tactofind.bench.rl import vec_text

    cfg = results["config"]
    seeds = (f"training {list(cfg['seeds'])}; evaluation {results['scripted'][0]['seed']}.."
             f"{results['scripted'][-1]['seed']}")
    lines = provenance(seeds, results["wall"], f"{workers}; {vec_text(cfg)} per seed",
                       ("stable-baselines3", "sb3-contrib"))
    return [f"- run: `tactofind bench rl {_flags(args)}`", *lines]


def _flags(args) -> str:
    """The call as flags, rebuilt from the namespace (also when called from a script)."""
    parts = []
    for key, value in sorted(vars(args).items()):
        if key in ("func", "command", "bench_command") or callable(value) \
                or value in (None, False, ""):
            continue
        flag = "--" + key.replace("_", "-")
        parts.append(flag if value is True else f"{flag} {shlex.quote(str(value))}")
    return " ".join(parts)
