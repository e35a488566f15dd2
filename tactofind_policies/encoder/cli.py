"""`tactofind encoder data|train|eval`: generate tapping data, train the encoder, score it.

Each command's flags are generated from its config (``tactofind_policies.encoder.config``:
``DataConfig``, ``TrainConfig`` with ``TrainFiles``, ``EvalConfig``).
"""

from __future__ import annotations

import argparse
import json
import sys

from tactofind_policies.encoder.config import (
    DEFAULT_DATA,  # noqa: F401  (its old home)
    DataConfig,
    EvalConfig,
    TrainConfig,
    TrainFiles,
)
from tactofind_policies.options import add_config_arguments, config_kwargs


def _data(args) -> int:
    from .data import generate

    cfg = DataConfig(**config_kwargs(DataConfig, args))
    kwargs = dict(split=cfg.object_split, poses=cfg.poses, jobs=cfg.workers, seed=cfg.seed,
                  tapping=cfg.tapping(), object_set=cfg.object_set)
    make_pool = getattr(args, "make_pool", None)  # set by the application (tactofind.jobs)
    if make_pool is None:
        if cfg.backend != "local" or cfg.address:
            print("--backend ray needs the `tactofind` command (tactofind.jobs)", file=sys.stderr)
            return 2
        summary = generate(cfg.out, **kwargs)
    else:
        with make_pool(cfg.backend, cfg.workers, cfg.address) as pool:
            summary = generate(cfg.out, **kwargs, map_fn=pool.imap_unordered,
                               workers=pool.workers)
    print(json.dumps({k: v for k, v in summary.items() if k != "errors"}, indent=2))
    for err in summary["errors"][:5]:
        print("failed rollout:", err)
    return 0


def _train(args) -> int:
    from tactofind_policies.shipping import ShipError, checkout_folder

    from . import weights

    try:
        cfg = TrainConfig(**config_kwargs(TrainConfig, args))
        files = TrainFiles(**config_kwargs(TrainFiles, args))
        if files.ship:  # before training: an installed package is refused now, not in an hour
            checkout_folder(weights.WEIGHTS_DIR, "tactofind encoder train --ship")
    except (ValueError, ShipError) as error:
        print(f"tactofind encoder train: {error}", file=sys.stderr)
        return 2
    from .train import train

    logdir = files.log_dir or f"runs/encoder-{cfg.arch}-{cfg.loss}"
    out = weights.DEFAULT_WEIGHTS if files.ship else files.out
    data = files.data[0] if len(files.data) == 1 else list(files.data)
    summary = train(data, cfg, logdir=logdir, out=out, resume=files.resume)
    if files.ship:
        from .dataset import save_sample
        from .train import resolve_split

        val = resolve_split(data, "val")
        if val is not None:  # the excerpt the shipped-weights test scores
            save_sample(val, weights.WEIGHTS_DIR / "val_sample.json")
    keep = ("weights", "steps", "train_seconds", "final_loss", "val_accuracy_5",
            "train_objects", "train_sequences")
    print(json.dumps({k: summary[k] for k in keep}, indent=2))
    return 0


def _eval(args) -> int:
    from .dataset import load_split
    from .evaluate import evaluate, format_result

    cfg = EvalConfig(**config_kwargs(EvalConfig, args))
    if cfg.baseline:
        from .baseline import RadialHistogramMatcher

        embedder, label = RadialHistogramMatcher(), "radial-histogram baseline"
    else:
        import torch

        from .weights import DEFAULT_WEIGHTS, load_encoder

        torch.set_num_threads(max(1, cfg.threads))
        embedder = load_encoder(cfg.weights)
        label = f"{embedder.arch} encoder ({cfg.weights or DEFAULT_WEIGHTS})"
    dataset = load_split(cfg.data, cfg.object_split)
    results = []
    for k in cfg.candidates:
        res = evaluate(embedder, dataset, candidates=k, trials=cfg.trials, seed=cfg.seed)
        results.append(res)
        print(f"{label}, {cfg.object_split}: {format_result(res)}")
    if cfg.json:
        print(json.dumps(results, indent=2))
    return 0


def add_subcommand(subparsers) -> None:
    """Add ``encoder`` with ``data``, ``train`` and ``eval``."""
    enc = subparsers.add_parser("encoder", help="touch encoder: dataset, training, evaluation")
    sub = enc.add_subparsers(dest="encoder_command", required=True)

    p = sub.add_parser("data", help="generate radial-tapping sequences (resumable shards)")
    add_config_arguments(p, DataConfig)
    p.set_defaults(func=_data)

    p = sub.add_parser("train", help="contrastive training on a dataset (TensorBoard logs)")
    add_config_arguments(p, TrainFiles)
    add_config_arguments(p, TrainConfig)
    p.set_defaults(func=_train)

    p = sub.add_parser("eval", help="identification accuracy (the paper's protocol)")
    add_config_arguments(p, EvalConfig)
    p.set_defaults(func=_eval)


if __name__ == "__main__":  # python -m tactofind_policies.encoder.cli ...
    parser = argparse.ArgumentParser(prog="tactofind")
    add_subcommand(parser.add_subparsers(dest="command", required=True))
    ns = parser.parse_args()
    raise SystemExit(ns.func(ns))
