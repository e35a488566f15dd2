"""Contrastive training of a touch encoder on a tapping dataset, on a wall-clock budget.

Each step draws ``batch_objects`` objects and two different poses of each (the positives), with
augmentation (contact dropout, xy jitter, yaw jitter and a random canonical half turn), and
minimises InfoNCE or the triplet loss. The learning rate warms up then follows a cosine over the
budget. A checkpoint (model, optimiser, step, elapsed time, sampler state) is written atomically
every ``ckpt_seconds`` and at the end; ``resume`` continues from it until the total budget is
spent. Scalars go to TensorBoard in ``logdir``; the final weights go to ``out``.
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from .config import PAIRS, TrainConfig  # noqa: F401  (re-exported: their home is .config)
from .dataset import TouchDataset, load_split
from .evaluate import evaluate
from .losses import get_loss
from .models import TouchEncoder, build_model, collate, full_config, sequence_features
from .weights import _atomic_write, save_weights


def resolve_split(data, split: str) -> TouchDataset | None:
    """``data/split`` if it exists, else ``data`` itself for the train split, else None.
    Several roots (a list) pool their sequences object by object: tapping alone and among
    distractors, say, so a positive pair can span both conditions, as a query tapped alone
    and its candidate tapped in the bin do in Identify-v1. Each pooled sequence's ``source`` is
    its root's index in ``data``."""
    if isinstance(data, (list, tuple)):
        found = [(i, resolve_split(root, split)) for i, root in enumerate(data)]
        found = [(i, d) for i, d in found if d is not None]
        if not found:
            return None
        pooled = TouchDataset.from_sequences(
            [dataclasses.replace(s, source=i) for i, d in found
             for seqs in d.by_object.values() for s in seqs])
        pooled.manifest = {"pooled": [d.manifest for _, d in found]}
        return pooled
    data = Path(data)
    if (data / split).is_dir():
        return load_split(data, split)
    if split == "train":
        return load_split(data)
    return None




class PairSampler:
    """Draws batches of (object, two poses) with augmentation; seeded, state can be saved.

    ``pairs="any"`` draws the two poses from all of an object's sequences. ``"across"`` draws
    them from two different pooled roots (sequence ``source``) where the object has more than
    one, so every positive pair spans two tapping conditions, as Identify-v1's query (tapped
    alone) and its candidate (tapped among neighbours) do.
    """

    def __init__(self, dataset: TouchDataset, batch_objects: int, max_len: int,
                 n_rot: int, seed: int, pairs: str = "any"):
        if pairs not in PAIRS:
            raise ValueError(f"pairs={pairs!r}: expected one of {PAIRS}")
        self.pairs = pairs
        data = dataset.filtered(min_points=3, min_poses=2)
        self.names = data.objects
        if len(self.names) < 2:
            raise ValueError(f"training needs at least 2 objects with 2+ usable sequences, "
                             f"got {len(self.names)}")
        self.seqs = [data.by_object[n] for n in self.names]
        self.batch_objects = min(batch_objects, len(self.names))
        self.max_len, self.n_rot = max_len, n_rot
        self.rng = np.random.default_rng(seed)

    def _two_poses(self, seqs: list) -> list:
        sources = sorted({s.source for s in seqs})
        if self.pairs == "across" and len(sources) > 1:
            a, b = self.rng.choice(sources, 2, replace=False)
            picks = []
            for src in (a, b):
                group = [s for s in seqs if s.source == src]
                picks.append(group[int(self.rng.integers(len(group)))])
            return picks
        return [seqs[k] for k in self.rng.choice(len(seqs), 2, replace=False)]

    def batch(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(features (B, L, F), lengths (B,), labels (B,)) with B = 2 * batch_objects."""
        rng = self.rng
        feats, labels = [], []
        for obj in rng.choice(len(self.names), self.batch_objects, replace=False):
            for seq in self._two_poses(self.seqs[obj]):
                off = 2.0 * math.pi * rng.integers(self.n_rot) / self.n_rot
                feats.append(sequence_features(*seq.as_tuple(), angle_offset=off,
                                               max_len=self.max_len, rng=rng, augment=True,
                                               frame_order=self.n_rot))
                labels.append(int(obj))
        x, lengths = collate(feats)
        return x, lengths, torch.tensor(labels)


def _lr_factor(cfg: TrainConfig, step: int, frac: float) -> float:
    warm = min(1.0, (step + 1) / max(1, cfg.warmup_steps))
    return warm * (0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * min(1.0, frac))))


def train(data, cfg: TrainConfig, logdir: str | Path = "runs/encoder",
          out: str | Path | None = None, resume: bool = False, progress: bool = True) -> dict:
    """Train (or resume) per ``cfg`` on ``data`` (a dataset root, or a list of roots pooled by
    ``resolve_split``); writes weights to ``out`` and returns a summary."""
    from torch.utils.tensorboard import SummaryWriter

    torch.set_num_threads(max(1, cfg.threads))
    torch.manual_seed(cfg.seed)
    logdir = Path(logdir)
    out = Path(out) if out is not None else logdir / "encoder.pt"
    train_set = resolve_split(data, "train")
    val_set = resolve_split(data, "val")
    sampler = PairSampler(train_set, cfg.batch_objects, cfg.max_len, cfg.n_rot, cfg.seed,
                          pairs=cfg.pairs)
    cfg.model = full_config(cfg.arch, cfg.model)
    model = build_model(cfg.arch, **cfg.model)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    loss_fn = get_loss(cfg.loss)
    loss_kw = {"temperature": cfg.temperature} if cfg.loss == "infonce" else {"margin": cfg.margin}
    step, elapsed = 0, 0.0
    ckpt = logdir / "checkpoint.pt"
    if resume and ckpt.is_file():
        state = torch.load(ckpt, map_location="cpu", weights_only=False)
        if state["config"]["arch"] != cfg.arch or state["config"]["loss"] != cfg.loss:
            raise ValueError(f"checkpoint {ckpt} is for {state['config']['arch']}/"
                             f"{state['config']['loss']}, not {cfg.arch}/{cfg.loss}")
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optim"])
        step, elapsed = state["step"], state["elapsed"]
        sampler.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])

    def save_ckpt():
        state = {"model": model.state_dict(), "optim": opt.state_dict(), "step": step,
                 "elapsed": elapsed, "rng": sampler.rng.bit_generator.state,
                 "torch_rng": torch.get_rng_state(), "config": asdict(cfg)}
        _atomic_write(ckpt, lambda fh: torch.save(state, fh))

    budget = cfg.minutes * 60.0
    writer = SummaryWriter(str(logdir))
    bar = tqdm(total=round(budget) if cfg.max_steps is None else cfg.max_steps,
               initial=round(elapsed) if cfg.max_steps is None else step,
               desc=f"train {cfg.arch}+{cfg.loss}", unit="s" if cfg.max_steps is None else "step",
               bar_format=None if cfg.max_steps else
               "{l_bar}{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}{postfix}]",
               disable=not progress)
    last_ckpt = last_val = elapsed
    losses: list[float] = []
    val_acc = None
    model.train()
    while True:
        frac = step / cfg.max_steps if cfg.max_steps else elapsed / max(budget, 1e-9)
        if frac >= 1.0 or (cfg.max_steps is None and elapsed >= budget):
            break
        t0 = time.perf_counter()
        for group in opt.param_groups:
            group["lr"] = cfg.lr * _lr_factor(cfg, step, frac)
        x, lengths, labels = sampler.batch()
        loss = loss_fn(model(x, lengths), labels, **loss_kw)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
        opt.step()
        step += 1
        dt = time.perf_counter() - t0
        elapsed += dt
        losses.append(float(loss.detach()))
        writer.add_scalar("train/loss", losses[-1], step)
        writer.add_scalar("train/lr", opt.param_groups[0]["lr"], step)
        bar.update(1 if cfg.max_steps else dt)
        bar.set_postfix(loss=f"{np.mean(losses[-50:]):.3f}", step=step)
        if val_set is not None and elapsed - last_val >= cfg.val_seconds:
            val_acc = _validate(model, cfg, val_set, writer, step)
            last_val = elapsed
        if elapsed - last_ckpt >= cfg.ckpt_seconds:
            save_ckpt()
            last_ckpt = elapsed
    bar.close()
    save_ckpt()
    if val_set is not None:
        val_acc = _validate(model, cfg, val_set, writer, step)
    writer.close()
    meta = {
        "train": asdict(cfg), "steps": step, "train_seconds": round(elapsed, 1),
        "final_loss": float(np.mean(losses[-50:])) if losses else None,
        "val_accuracy_5": val_acc, "train_objects": len(sampler.names),
        "train_sequences": sum(len(s) for s in sampler.seqs),
        "dataset_manifest": train_set.manifest, "torch": torch.__version__,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
    }
    model.eval()
    save_weights(out, model, cfg.arch, dict(cfg.model), n_rot=cfg.n_rot, max_len=256,
                 meta=meta)
    return {**meta, "weights": str(out)}


def _validate(model, cfg: TrainConfig, val_set: TouchDataset, writer, step: int) -> float:
    """Quick 5-candidate accuracy on the val split, logged to TensorBoard."""
    model.eval()
    enc = TouchEncoder(model, cfg.arch, cfg.model, n_rot=cfg.n_rot)
    try:
        res = evaluate(enc, val_set, candidates=5, trials=200, seed=123)
    except ValueError:
        model.train()
        return None
    writer.add_scalar("val/accuracy_5", res["accuracy"], step)
    model.train()
    return res["accuracy"]
