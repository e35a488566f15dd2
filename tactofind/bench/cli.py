"""`tactofind bench tables|replay|rl`: the paper's tables, their replays, and learned-vs-scripted RL.

    tactofind bench tables [--only NAME ...] [--scenes N] [--seed-start S] [--rows ROW ...]
                           [--budget-minutes M] [--backend local|ray] [--address A]
                           [--workers W] [--out DIR | --publish]
    tactofind bench replay [--only NAME ...] [--records DIR] [--per-row N] [--report PATH]
    tactofind bench rl --task Localize-v1 --algo maskable_ppo --control primitive --steps 4096 \
        --seeds 3 --eval-episodes 20 --object-set primitives [--backend ray] [--out DIR | --publish]

``tables`` writes ``DIR/NAME.md`` and the per-scene records ``DIR/NAME.json`` for each NAME
among localization, interaction, encoder, retrieval, grasp (and twin, the kinematic twin's
agreement with physics, when named); a rerun resumes from the records already written. ``rl``
trains one agent per training seed (one job unit, hence one Ray task, per seed) and writes
``<out>/rl_<task>_<control>_<algo>.md`` (table), ``.png`` (learning curve) and ``.json`` (raw
evaluation episodes). ``replay`` re-runs a few recorded scenes of every row of
``DIR/NAME.json`` at the checked-out commit and reports which rows still hold
(``tactofind.bench.replay``). ``tables`` and ``rl`` write into ``--out`` (default
``./bench_results``); only ``--publish`` writes into the checkout's ``benchmarks/results``,
and it refuses development seeds (below 1,000,000). Each command's flags are generated from
its config dataclass (``TablesConfig``, ``ReplayConfig``,
``tactofind_policies.rl.config.RLConfig``).
"""

from __future__ import annotations

import inspect
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

from tactofind.bench.options import add_config_arguments, config_kwargs
from tactofind.jobs import add_backend_arguments, pool_from_args
from tactofind_envs.seeds import EVAL_SEED_START
from tactofind_policies.options import option

DEFAULT_OUT = "bench_results"  # in the current directory: never the published folder by default
TABLES = ("localization", "interaction", "encoder", "retrieval", "grasp")  # the paper's
ALL_TABLES = (*TABLES, "twin")  # and the kinematic twin's agreement with physics


def table_module(name: str):
    """The table module ``tactofind.bench.<name>`` (a table of ``ALL_TABLES``)."""
    import importlib

    if name not in ALL_TABLES:
        raise KeyError(name)
    return importlib.import_module(f"tactofind.bench.{name}")


@dataclass
class TablesConfig:
    """``tactofind bench tables``: which tables, on how many scenes, into which folder."""

    only: list = option(factory=lambda: list(TABLES), nargs="+", choices=ALL_TABLES,
                        metavar="NAME", help=f"tables to run (default: all of {', '.join(TABLES)}; "
                                             f"also: {', '.join(ALL_TABLES[len(TABLES):])})")
    scenes: int = option(200, help="scenes (episodes, trials) per row")
    seed_start: int = option(EVAL_SEED_START, help="first seed (published tables from the "
                                                   "default; tune below it)")
    out: str | None = option(None, help=f"folder for NAME.md/NAME.json (default: ./{DEFAULT_OUT})")
    publish: bool = option(False, help="write into the checkout's benchmarks/results (seeds from "
                                       f"{EVAL_SEED_START:,} only; not with --out)")
    rows: list | None = option(None, nargs="+", help="a subset of the table's rows (every table "
                                                     "takes them; the twin's rows are scenarios)")
    weights: list = option(factory=list, action="append", metavar="NAME=PATH",
                           help="encoder only: extra encoder weights scored beside the shipped "
                                "ones")
    object_set: str | None = option(None, help="twin only: the envs' object set (default: the "
                                               "mesh set's train split)")
    budget_minutes: float | None = option(None, help="stop taking finished scenes after this "
                                                     "long: the records so far are rendered, a "
                                                     "rerun resumes from them")
    fresh: bool = option(False, help="ignore records already written")
    render_only: list | None = option(None, nargs="*", metavar="DIR",
                                      help="run nothing: write NAME.md from the records in --out "
                                           "(and in these other output folders)")
    measured_at: str | None = option(None, metavar="COMMIT",
                                     help="with --render-only: the commit the records were "
                                          "measured at")
    progress: bool = option(True, help="a progress bar per table")

    def options(self, name: str) -> dict:
        """The run options of table ``name``: what records depend on, and its rows."""
        module = table_module(name)
        options = {}
        if self.rows and "rows" in inspect.signature(module.units).parameters:
            options["rows"] = tuple(self.rows)
        weights = dict(item.partition("=")[::2] for item in self.weights)
        if name == "encoder" and weights:
            options["weights"] = weights
        if name == "twin" and self.object_set is not None:
            options["object_set"] = self.object_set
        return options


@dataclass
class ReplayConfig:
    """``tactofind bench replay``: which tables' records to re-run, and how many per row."""

    only: list = option(factory=lambda: list(TABLES), nargs="+", choices=ALL_TABLES,
                        metavar="NAME", help=f"tables to check (default: all of {', '.join(TABLES)})")
    records: str = option("benchmarks/results", help="folder of the NAME.json records to replay")
    per_row: int = option(2, help="recorded scenes re-run per row")
    report: str | None = option(None, metavar="PATH",
                                help="write the markdown report here (default: print it)")


def add_subcommand(subparsers) -> None:
    from tactofind_envs.splits import SPLITS
    from tactofind_policies.rl.config import RLConfig

    bench = subparsers.add_parser("bench", help="benchmarks: the paper's tables, learned vs scripted",
                                  description=__doc__.splitlines()[0])
    sub = bench.add_subparsers(dest="bench_command", required=True)

    tables = sub.add_parser("tables", help="the paper's tables, with per-scene records")
    add_config_arguments(tables, TablesConfig)
    add_backend_arguments(tables)
    tables.set_defaults(func=run_tables)

    replay = sub.add_parser("replay", help="re-run recorded scenes: do the tables' rows still hold?")
    add_config_arguments(replay, ReplayConfig)
    add_backend_arguments(replay)
    replay.set_defaults(func=run_replay)

    rl = sub.add_parser("rl", help="train SB3 agents and compare them with the scripted policy")
    add_config_arguments(rl, RLConfig)
    rl.add_argument("--object-split", default=None, choices=SPLITS,
                    help="env_kwargs' object_split (the mesh set's split)")
    rl.add_argument("--num-objects", type=int, default=None, help="env_kwargs' num_objects")
    rl.add_argument("--ship", action="store_true",
                    help="copy training seed 0's agent to tactofind_policies/agents/ of the "
                         "source checkout (refused for an installed package)")
    rl.add_argument("--out", default=None,
                    help="folder for the report (.md), its episodes (.json) and learning curve "
                         f"(.png) (default: ./{DEFAULT_OUT})")
    rl.add_argument("--publish", action="store_true",
                    help="write into the checkout's benchmarks/results (evaluation seeds from "
                         f"{EVAL_SEED_START:,} only; not with --out)")
    add_backend_arguments(rl, workers_default=1)
    rl.set_defaults(func=run_rl)


def output_folder(out: str | None, publish: bool, first_seed: int) -> str:
    """Where a bench command writes: ``--out`` (default ``./bench_results``), or with
    ``--publish`` the checkout's ``benchmarks/results``. ValueError for ``--publish`` with
    ``--out``, with development seeds (below ``EVAL_SEED_START``), outside a checkout or with
    uncommitted changes to the world (``tactofind.bench.world_fingerprint``)."""
    from tactofind.bench.provenance import REPO, RESULTS

    if not publish:
        return out or DEFAULT_OUT
    if out is not None:
        raise ValueError(f"--publish writes into {RESULTS}: leave out --out")
    if first_seed < EVAL_SEED_START:
        raise ValueError(f"--publish: published results use seeds from {EVAL_SEED_START:,}, "
                         f"not {first_seed:,} (develop on lower seeds with --out)")
    if not (REPO / "pyproject.toml").is_file():
        raise ValueError(f"--publish writes into a checkout's benchmarks/results; {REPO} is an "
                         "installed package")
    from tactofind.bench.world_fingerprint import WORLD_PATHS, is_reproducible, world_fingerprint

    world = world_fingerprint()
    if not is_reproducible(world):
        raise ValueError(f"--publish: the world is {world}: commit the changes under "
                         f"{', '.join(WORLD_PATHS)} first, so that published records name a "
                         "world others can check out")
    return str(RESULTS)


def run_tables(args) -> int:
    from tactofind.bench.runner import render_table, run_table

    cfg = TablesConfig(**config_kwargs(TablesConfig, args))
    if cfg.scenes < 1:
        print("--scenes must be at least 1", file=sys.stderr)
        return 2
    try:
        cfg.out = output_folder(cfg.out, cfg.publish, cfg.seed_start)
    except ValueError as error:
        print(f"tactofind bench tables: {error}", file=sys.stderr)
        return 2
    if cfg.render_only is not None:
        for name in cfg.only:
            options = {k: v for k, v in cfg.options(name).items() if k != "rows"}
            path = render_table(table_module(name), cfg.out, tuple(cfg.render_only),
                                cfg.measured_at, **options)
            print(f"{name}: -> {path}")
        return 0
    budget_s = None if cfg.budget_minutes is None else 60 * cfg.budget_minutes
    with pool_from_args(args) as pool:
        for name in cfg.only:
            result = run_table(table_module(name), cfg.scenes, cfg.seed_start, pool, cfg.out,
                               progress=cfg.progress, fresh=cfg.fresh, budget_s=budget_s,
                               **cfg.options(name))
            print(f"{name}: {result['ran']} scenes run, {len(result['records'])} records, "
                  f"{result['wall']:.0f} s -> {result['markdown']}", flush=True)
    return 0


def run_replay(args) -> int:
    import time

    from tactofind.bench.provenance import provenance
    from tactofind.bench.replay import render, replay_table
    from tactofind_envs.atomic import atomic_write

    cfg = ReplayConfig(**config_kwargs(ReplayConfig, args))
    if cfg.per_row < 1:
        print("--per-row must be at least 1", file=sys.stderr)
        return 2
    paths = {name: Path(cfg.records) / f"{name}.json" for name in cfg.only}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        print(f"no records to replay: {', '.join(missing)} not found", file=sys.stderr)
        return 2
    start = time.perf_counter()
    try:
        with pool_from_args(args) as pool:
            results = {name: replay_table(table_module(name), path, cfg.per_row, pool)
                       for name, path in paths.items()}
            workers = pool.describe()
    except ValueError as error:  # records of another version of the table
        print(error, file=sys.stderr)
        return 2
    lines = ["# Do the published records hold at this commit?", "",
             f"Up to {cfg.per_row} recorded scenes per row re-run at this commit "
             "(`tactofind.bench.replay`), their recorded fields compared (timing aside). A "
             "change that touches most scenes shows; one that touches few (such as a new "
             "encoder) can pass unseen, so rows whose inputs changed are re-measured whatever "
             "their replays say.", "", *render(results), "",
             *provenance(f"the recorded seeds of {cfg.records}", time.perf_counter() - start,
                         workers)]
    text = "\n".join(lines) + "\n"
    if cfg.report:
        atomic_write(Path(cfg.report), text)
        print(f"replay: -> {cfg.report}")
    else:
        print(text, end="")
    return 0


def rl_config(args):
    """The ``RLConfig`` of a parsed ``bench rl`` call (TypeError or ValueError naming a bad
    flag), with ``--object-split`` and ``--num-objects`` in its env keywords."""
    from tactofind_policies.rl.config import RLConfig

    env_kwargs = {}
    if args.object_split:
        env_kwargs["object_split"] = args.object_split
    if args.num_objects is not None:
        env_kwargs["num_objects"] = args.num_objects
    fields = config_kwargs(RLConfig, args)
    return RLConfig(**{**fields, "env_kwargs": {**env_kwargs, **fields["env_kwargs"]}})


def run_rl(args) -> int:
    from tactofind.bench.rl import has_curve, write_report
    from tactofind_policies.rl.harness import summarize, train_and_evaluate
    from tactofind_policies.rl.plots import plot_learning_curve

    if args.seeds < 1:
        print("--seeds must be at least 1", file=sys.stderr)
        return 2
    from tactofind_policies.shipping import ShipError

    try:
        cfg = rl_config(args)
        out = output_folder(args.out, args.publish, cfg.eval_seed_base)
        if args.ship:  # before training: an installed package is refused now, not in an hour
            ship_folder(cfg)
        check_env_kwargs(cfg)
    except (TypeError, ValueError, ShipError) as error:
        print(f"tactofind bench rl: {error}", file=sys.stderr)
        return 2
    with pool_from_args(args) as pool:
        results = train_and_evaluate(cfg, map_fn=pool.imap_unordered)
        workers = pool.describe()
    png = None
    if has_curve(results):  # no curve points: no plot of an empty curve
        # The curve is evaluated on the first curve_episodes evaluation seeds: so is the level.
        scripted = summarize(results["scripted"][: cfg.curve_episodes], ())
        png = f"{cfg.name}.png"
        plot_learning_curve(results["curves"], scripted, Path(out) / png,
                            f"{cfg.task}, {cfg.control} control: {cfg.algo} ({cfg.steps} steps, "
                            f"{len(cfg.seeds)} seeds) vs scripted")
    path = write_report(results, out, rl_provenance(results, args, workers), png)
    print(Path(path).read_text())
    if args.ship:
        from tactofind.bench.provenance import commit
        from tactofind_policies.learned import ship_agent

        shipped = ship_agent(results, measured_at=commit())
        print(f"shipped {shipped} ({shipped.stat().st_size / 1e6:.2f} MB)")
    return 0


def ship_folder(cfg):
    """The checkout's agents folder that ``--ship`` writes into (ShipError for an installed
    package, ValueError for a run that keeps no model to ship)."""
    from tactofind_policies import learned
    from tactofind_policies.shipping import checkout_folder

    if not cfg.log_dir:
        raise ValueError("--ship ships the model saved in --log-dir: leave out --log-dir ''")
    return checkout_folder(learned.AGENTS_DIR, "tactofind bench rl --ship")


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
    """The call as flags, rebuilt from the namespace (also when called from a script): every
    value but None and an unset switch, so ``--curve-points 0`` and ``--log-dir ''`` stay."""
    parts = []
    for key, value in sorted(vars(args).items()):
        if key in ("func", "command", "bench_command") or callable(value) \
                or value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            parts.append(flag)
        elif isinstance(value, list | tuple):
            parts.append(" ".join([flag, *(shlex.quote(str(v)) for v in value)]))
        else:
            parts.append(f"{flag} {shlex.quote(str(value))}")
    return " ".join(parts)
