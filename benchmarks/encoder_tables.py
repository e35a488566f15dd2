"""Table III (architecture x objective, 5 and 3 candidates) and Table II's identification column.

Evaluates trained encoders (and the radial-histogram baseline) with the paper's protocol on the
val (novel objects), train and test splits of a tapping dataset, and writes a Markdown table with
the paper's numbers beside ours, plus the command, seeds, versions and machine.

    python benchmarks/encoder_tables.py --data runs/touch-data \
        --weights transformer+infonce=tactofind_policies/encoder/weights/encoder.pt \
        --weights lstm+infonce=runs/encoder-lstm-infonce/encoder.pt \
        --weights transformer+triplet=runs/encoder-transformer-triplet/encoder.pt \
        [--ablation "No Relocalization=runs/touch-data-noreloc"] [--out benchmarks/results/...]

An ablation dataset folder holds a ``val`` (and optionally ``train``) split generated with the
corresponding tapping options; it is scored with the transformer+infonce weights.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch

from tactofind_policies.encoder import RadialHistogramMatcher, load_encoder
from tactofind_policies.encoder.dataset import load_split
from tactofind_policies.encoder.evaluate import evaluate

PAPER_III = {  # (5 objects, 3 objects), percent +- standard error
    "transformer+infonce": ("69.8 +- 1.2", "80.3 +- 1.0"),
    "lstm+infonce": ("65.7 +- 1.3", "77.0 +- 1.2"),
    "transformer+triplet": ("52.3 +- 1.4", "64.8 +- 1.3"),
}
PAPER_II = {  # val accuracy (5), train accuracy (5), successful taps
    "Ours": ("69.8 +- 1.2", "88.4 +- 0.9", "228.4 +- 0.7"),
    "No Relocalization": ("58.5 +- 1.4", "61.8 +- 1.3", "157.1 +- 0.8"),
    "Noisy Sensors": ("54.4 +- 1.4", "59.3 +- 1.4", "183.8 +- 0.7"),
}
LABELS = {"transformer+infonce": "Transformer + InfoNCE (ours)",
          "lstm+infonce": "LSTM + InfoNCE", "transformer+triplet": "Transformer + Triplet"}


def pct(res: dict | None) -> str:
    """'71.2 +- 2.0' from an evaluate() result."""
    if res is None:
        return "n/a"
    return f"{100 * res['accuracy']:.1f} +- {100 * res['stderr']:.1f}"


def contacts(dataset) -> str:
    """Mean (+- s.e.) number of recorded contacts per rollout."""
    n = np.array([len(s.points) for v in dataset.by_object.values() for s in v], float)
    return f"{n.mean():.1f} +- {n.std(ddof=1) / np.sqrt(len(n)):.1f}" if len(n) > 1 else "n/a"


def maybe_split(root: Path, split: str):
    """The split if its folder exists, else None."""
    return load_split(root, split) if (root / split).is_dir() else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, type=Path, help="dataset root (train/ val/ test/)")
    ap.add_argument("--weights", action="append", default=[], metavar="ARCH+LOSS=PATH")
    ap.add_argument("--ablation", action="append", default=[], metavar="NAME=DIR")
    ap.add_argument("--trials", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/encoder_tables.md"))
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    start = time.perf_counter()
    splits = {s: maybe_split(args.data, s) for s in ("train", "val", "test")}
    if splits["val"] is None:
        raise SystemExit(f"no val split under {args.data}")
    embedders = {"radial-histogram baseline": RadialHistogramMatcher()}
    meta = {}
    for item in args.weights:
        key, _, path = item.partition("=")
        enc = load_encoder(path)
        embedders[key] = enc
        meta[key] = {"path": path, "train_seconds": enc.meta.get("train_seconds"),
                     "steps": enc.meta.get("steps"),
                     "train_sequences": enc.meta.get("train_sequences")}

    def score(emb, split, k):
        data = splits[split]
        if data is None:
            return None
        return evaluate(emb, data, candidates=k, trials=args.trials, seed=args.seed)

    results = {name: {(s, k): score(e, s, k) for s in ("val", "test", "train") for k in (5, 3)}
               for name, e in embedders.items()}
    lines = ["# Touch encoder: identification accuracy (Tables II and III)", "",
             f"Accuracy in percent +- standard error over {args.trials} trials "
             f"(seed {args.seed}), the paper's protocol: target touched at one pose, each "
             "candidate at another; success when the target's candidate has the highest cosine "
             "similarity. `val` and `test` hold novel objects.", "",
             "## Table III: architecture and objective", "",
             "| Method | val, 5 objects | val, 3 objects | test, 5 | test, 3 | "
             "paper, 5 objects | paper, 3 objects |", "|---|---|---|---|---|---|---|"]
    for name in list(PAPER_III) + ["radial-histogram baseline"]:
        if name not in results:
            continue
        r = results[name]
        paper = PAPER_III.get(name, ("-", "-"))
        lines.append(f"| {LABELS.get(name, name)} | {pct(r[('val', 5)])} | {pct(r[('val', 3)])}"
                     f" | {pct(r[('test', 5)])} | {pct(r[('test', 3)])} | {paper[0]} |"
                     f" {paper[1]} |")
    lines += ["", "## Table II: identification with the interaction strategy (5 objects)", "",
              "| Tapping | val accuracy | train accuracy | contacts per rollout | "
              "paper val | paper train | paper successful taps |",
              "|---|---|---|---|---|---|---|"]
    ours = embedders.get("transformer+infonce")
    if ours is not None:
        r = results["transformer+infonce"]
        p = PAPER_II["Ours"]
        lines.append(f"| Ours | {pct(r[('val', 5)])} | {pct(r[('train', 5)])} | "
                     f"{contacts(splits['val'])} | {p[0]} | {p[1]} | {p[2]} |")
        for item in args.ablation:
            name, _, folder = item.partition("=")
            val, tr = maybe_split(Path(folder), "val"), maybe_split(Path(folder), "train")
            rv = evaluate(ours, val, 5, args.trials, args.seed) if val else None
            rt = evaluate(ours, tr, 5, args.trials, args.seed) if tr else None
            p = PAPER_II.get(name, ("-", "-", "-"))
            lines.append(f"| {name} | {pct(rv)} | {pct(rt)} | "
                         f"{contacts(val) if val else 'n/a'} | {p[0]} | {p[1]} | {p[2]} |")
    sizes = {s: (len(d.objects), len(d)) for s, d in splits.items() if d is not None}
    lines += ["", "## Setup", "",
              "Dataset (objects, rollouts): " + ", ".join(f"{s} {o}/{n}" for s, (o, n)
                                                         in sizes.items()),
              f"Dataset manifest (train): `{json.dumps(splits['train'].manifest if splits['train'] else {}, sort_keys=True)}`",  # noqa: E501
              f"Weights: `{json.dumps(meta, sort_keys=True)}`",
              f"Command: `python {' '.join(sys.argv if argv is None else ['benchmarks/encoder_tables.py', *argv])}`",  # noqa: E501
              f"Versions: python {platform.python_version()}, torch {torch.__version__}, "
              f"numpy {np.__version__}; machine {platform.machine()}, "
              f"{torch.get_num_threads()} torch threads; evaluation took "
              f"{time.perf_counter() - start:.0f} s.", ""]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(args.out)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
