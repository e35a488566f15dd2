"""The configuration of an encoder training run, light enough for the command line.

``TrainConfig`` and the names its fields take live here, apart from the training code
(``tactofind_policies.encoder.train``, which re-exports them), so that
``tactofind encoder train --help`` builds its flags from the config without importing torch.
The tuples name what ``models.ARCHS`` and ``losses.LOSSES`` define (a test checks they agree).
"""

from __future__ import annotations

from dataclasses import dataclass

from tactofind_policies.options import option

ARCH_NAMES = ("transformer", "lstm")  # models.ARCHS
LOSS_NAMES = ("infonce", "triplet")  # losses.LOSSES
PAIRS = ("any", "across")  # train.PairSampler's positive pairs
FRAME_ORDERS = (2, 3, 4)  # models.TouchEncoder's n_rot: the canonical frame's symmetry


@dataclass
class TrainConfig:
    """Everything that defines a training run (saved in checkpoints and weights' meta)."""

    arch: str = option("transformer", choices=ARCH_NAMES, help="encoder architecture")
    loss: str = option("infonce", choices=LOSS_NAMES, help="contrastive loss")
    minutes: float = option(20.0, flag="--budget-minutes", aliases=("--minutes",),
                            help="wall-clock training budget in minutes")
    max_steps: int | None = option(None, flag="--steps",
                                   help="stop after this many steps instead (default: the "
                                        "wall-clock budget decides)")
    batch_objects: int = option(48, help="objects per batch (two poses each)")
    lr: float = option(1e-3, help="peak learning rate (AdamW)")
    weight_decay: float = option(1e-4, help="AdamW weight decay")
    warmup_steps: int = option(100, help="linear learning-rate warm-up steps before the cosine")
    temperature: float = option(0.1, help="InfoNCE temperature (--loss infonce)")
    margin: float = option(0.2, help="triplet margin (--loss triplet)")
    max_len: int = option(128, help="contact points kept per training sequence")
    n_rot: int = option(3, flag="--frame-order", choices=FRAME_ORDERS,
                        help="canonical-frame symmetry (2: principal axis, 3: finger directions, "
                             "the default)")
    seed: int = option(0, help="seed of the initial weights and batches")
    threads: int = option(2, help="torch CPU threads")
    ckpt_seconds: float = option(60.0, help="seconds between checkpoints in --log-dir")
    val_seconds: float = option(120.0, help="seconds between validation scores (val split)")
    pairs: str = option("any", choices=PAIRS,
                        help="positive pairs: any two poses of an object, or (several --data "
                             "roots) two poses from different roots, e.g. one tapped alone, one "
                             "in a bin")
    model: dict = option(factory=dict, metavar="JSON",
                         help="architecture settings over the defaults, e.g. '{\"dim\": 64}'")
