"""`tactofind encoder data|train|eval`: generate tapping data, train the encoder, score it."""

from __future__ import annotations

import argparse
import json

DEFAULT_DATA = "runs/touch-data"  # git-ignored


def _data(args) -> int:
    from .data import generate

    tapping = {"friction": args.friction, "static_objects": args.static_objects,
               "sensor_noise": args.sensor_noise, "relocalize": not args.no_relocalize,
               "num_objects": args.num_objects}
    make_pool = getattr(args, "make_pool", None)  # set by the application (tactofind.jobs)
    if make_pool is None:
        if args.backend != "local" or args.address:
            print("--backend ray needs the `tactofind` command (tactofind.jobs)")
            return 2
        summary = generate(args.out, split=args.split, poses=args.poses, jobs=args.workers,
                           seed=args.seed, tapping=tapping, object_set=args.object_set)
    else:
        with make_pool(args.backend, args.workers, args.address) as pool:
            summary = generate(args.out, split=args.split, poses=args.poses, jobs=args.workers,
                               seed=args.seed, tapping=tapping, object_set=args.object_set,
                               map_fn=pool.imap_unordered, workers=pool.workers)
    print(json.dumps({k: v for k, v in summary.items() if k != "errors"}, indent=2))
    for err in summary["errors"][:5]:
        print("failed rollout:", err)
    return 0


def _train(args) -> int:
    from .train import TrainConfig, train

    cfg = TrainConfig(arch=args.arch, loss=args.loss, minutes=args.minutes,
                      max_steps=args.steps, seed=args.seed, threads=args.threads,
                      batch_objects=args.batch_objects, lr=args.lr, n_rot=args.frame_order,
                      pairs=args.pairs)
    logdir = args.logdir or f"runs/encoder-{args.arch}-{args.loss}"
    out = args.out
    if args.ship:
        from .weights import DEFAULT_WEIGHTS

        out = DEFAULT_WEIGHTS
    data = args.data[0] if len(args.data) == 1 else list(args.data)
    summary = train(data, cfg, logdir=logdir, out=out, resume=args.resume)
    if args.ship:
        from .dataset import save_sample
        from .train import resolve_split
        from .weights import WEIGHTS_DIR

        val = resolve_split(data, "val")
        if val is not None:  # the excerpt the shipped-weights test scores
            save_sample(val, WEIGHTS_DIR / "val_sample.json")
    keep = ("weights", "steps", "train_seconds", "final_loss", "val_accuracy_5",
            "train_objects", "train_sequences")
    print(json.dumps({k: summary[k] for k in keep}, indent=2))
    return 0


def _eval(args) -> int:
    from .dataset import load_split
    from .evaluate import evaluate, format_result

    if args.baseline:
        from .baseline import RadialHistogramMatcher

        embedder, label = RadialHistogramMatcher(), "radial-histogram baseline"
    else:
        import torch

        from .weights import DEFAULT_WEIGHTS, load_encoder

        torch.set_num_threads(max(1, args.threads))
        embedder = load_encoder(args.weights)
        label = f"{embedder.arch} encoder ({args.weights or DEFAULT_WEIGHTS})"
    dataset = load_split(args.data, args.split)
    results = []
    for k in args.candidates:
        res = evaluate(embedder, dataset, candidates=k, trials=args.trials, seed=args.seed)
        results.append(res)
        print(f"{label}, {args.split}: {format_result(res)}")
    if args.json:
        print(json.dumps(results, indent=2))
    return 0


def add_subcommand(subparsers) -> None:
    """Add ``encoder`` with ``data``, ``train`` and ``eval``."""
    enc = subparsers.add_parser("encoder", help="touch encoder: dataset, training, evaluation")
    sub = enc.add_subparsers(dest="encoder_command", required=True)

    p = sub.add_parser("data", help="generate radial-tapping sequences (resumable shards)")
    p.add_argument("--out", required=True, help="dataset root; shards go to OUT/SPLIT/")
    p.add_argument("--split", default="train", choices=["train", "val", "test"],
                   help="the object split to tap (default train)")
    p.add_argument("--poses", type=int, default=20, help="random poses per object")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes (local) or CPUs of an embedded Ray (default 2)")
    p.add_argument("--jobs", type=int, dest="workers", default=argparse.SUPPRESS,
                   help=argparse.SUPPRESS)  # deprecated: the old name of --workers
    p.add_argument("--backend", default="local", choices=["local", "ray"],
                   help="local: a process pool (default); ray: Ray core tasks")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join ('auto' after `ray start --head`)")
    p.add_argument("--seed", type=int, default=0,
                   help="base seed of the rollouts (hashed with object and pose; default 0)")
    p.add_argument("--friction", type=float, default=0.5,
                   help="the tapped world's friction (default 0.5)")
    p.add_argument("--sensor-noise", type=float, default=0.0,
                   help="the world's sensor_noise (default 0)")
    p.add_argument("--static-objects", action="store_true", help="objects cannot move")
    p.add_argument("--no-relocalize", action="store_true", help="disable hand relocalization")
    p.add_argument("--num-objects", type=int, default=1,
                   help="objects in the bin: the tapped one and N-1 distractors of the split")
    p.add_argument("--object-set", default=None, help="folder of your own meshes")
    p.set_defaults(func=_data)

    p = sub.add_parser("train", help="contrastive training on a dataset (TensorBoard logs)")
    p.add_argument("--data", required=True, nargs="+",
                   help="dataset root (with train/ and maybe val/); several roots are pooled "
                        "object by object (e.g. tapping alone and among distractors)")
    p.add_argument("--arch", default="transformer", choices=["transformer", "lstm"],
                   help="encoder architecture (default transformer)")
    p.add_argument("--loss", default="infonce", choices=["infonce", "triplet"],
                   help="contrastive loss (default infonce)")
    p.add_argument("--minutes", type=float, default=20.0, help="wall-clock training budget")
    p.add_argument("--steps", type=int, default=None, help="stop after N steps instead")
    p.add_argument("--logdir", default=None, help="TensorBoard and checkpoint folder")
    p.add_argument("--out", default=None, help="weights file (default LOGDIR/encoder.pt)")
    p.add_argument("--resume", action="store_true", help="continue from LOGDIR/checkpoint.pt")
    p.add_argument("--ship", action="store_true",
                   help="write the package's default weights (and a val excerpt for its test)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the initial weights and batches (default 0)")
    p.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    p.add_argument("--batch-objects", type=int, default=48, help="objects per batch (x2 poses)")
    p.add_argument("--lr", type=float, default=1e-3, help="learning rate (default 1e-3)")
    p.add_argument("--frame-order", type=int, default=3, choices=[2, 3, 4],
                   help="canonical-frame symmetry (2: principal axis, 3: finger directions)")
    p.add_argument("--pairs", default="any", choices=["any", "across"],
                   help="positive pairs: any two poses of an object, or (several --data roots) "
                        "two poses from different roots, e.g. one tapped alone, one in a bin")
    p.set_defaults(func=_train)

    p = sub.add_parser("eval", help="identification accuracy (the paper's protocol)")
    p.add_argument("--split", default="val", choices=["train", "val", "test"],
                   help="the dataset split scored (default val)")
    p.add_argument("--candidates", type=int, nargs="+", default=[5],
                   help="objects per trial (several values allowed: --candidates 5 3)")
    p.add_argument("--trials", type=int, default=500,
                   help="identification trials per candidate count (default 500)")
    p.add_argument("--weights", default=None, help="weights file (default: shipped)")
    p.add_argument("--data", default=DEFAULT_DATA, help="dataset root")
    p.add_argument("--baseline", action="store_true", help="score the radial-histogram matcher")
    p.add_argument("--seed", type=int, default=0, help="seed of the trials' draws (default 0)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--json", action="store_true", help="also print results as JSON")
    p.set_defaults(func=_eval)


if __name__ == "__main__":  # python -m tactofind_policies.encoder.cli ...
    parser = argparse.ArgumentParser(prog="tactofind")
    add_subcommand(parser.add_subparsers(dest="command", required=True))
    ns = parser.parse_args()
    raise SystemExit(ns.func(ns))
