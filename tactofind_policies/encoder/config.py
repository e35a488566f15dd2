"""The configurations of the ``tactofind encoder`` commands, light enough for the command line.

``TrainConfig`` (a training run) and the names its fields take live here, apart from the
training code (``tactofind_policies.encoder.train``, which re-exports them), with
``DataConfig`` (``encoder data``), ``TrainFiles`` (what ``encoder train`` reads and writes)
and ``EvalConfig`` (``encoder eval``): the commands' flags are generated from them
(``tactofind_policies.options``) without importing torch. The tuples name what
``models.ARCHS`` and ``losses.LOSSES`` define (a test checks they agree).
"""

from __future__ import annotations

from dataclasses import dataclass

from tactofind_envs.splits import SPLITS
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


DEFAULT_DATA = "runs/touch-data"  # git-ignored
BACKENDS = ("local", "ray")  # tactofind.jobs.BACKENDS (this library may not import it)


@dataclass
class DataConfig:
    """``tactofind encoder data``: which objects to tap, how often, in which world, on which
    workers."""

    out: str = option(metavar="DIR", help="dataset root; shards go to DIR/SPLIT/")
    object_split: str = option("train", choices=SPLITS, aliases=("--split",),
                               help="the object split to tap (default train)")
    poses: int = option(20, help="random poses per object")
    seed: int = option(0, help="base seed of the rollouts (hashed with object and pose)")
    friction: float = option(0.5, help="the tapped world's friction")
    sensor_noise: float = option(0.0, help="the world's sensor_noise")
    static_objects: bool = option(False, help="objects cannot move")
    relocalize: bool = option(True, help="hand relocalization after a touching tap")
    num_objects: int = option(1, help="objects in the bin: the tapped one and N-1 distractors "
                                      "of the split")
    object_set: str | None = option(None, help="folder of your own meshes (default: the "
                                               "committed mesh set)")
    workers: int = option(2, aliases=("--jobs",),
                          help="worker processes (local) or CPUs of an embedded Ray")
    backend: str = option("local", choices=BACKENDS,
                          help="local: a process pool (default); ray: Ray core tasks")
    address: str | None = option(None, help="Ray cluster to join ('auto' after `ray start "
                                            "--head`); without it --backend ray starts an "
                                            "embedded local Ray")

    def tapping(self) -> dict:
        """The tapped world's keywords (``data.generate``'s ``tapping``)."""
        return {"friction": self.friction, "static_objects": self.static_objects,
                "sensor_noise": self.sensor_noise, "relocalize": self.relocalize,
                "num_objects": self.num_objects}


@dataclass
class TrainFiles:
    """``tactofind encoder train``: what it reads and writes, beside its ``TrainConfig``."""

    data: list = option(nargs="+", metavar="DIR",
                        help="dataset root (with train/ and maybe val/); several roots are pooled "
                             "object by object (e.g. tapping alone and among distractors)")
    log_dir: str | None = option(None, aliases=("--logdir",),
                                 help="TensorBoard and checkpoint folder (default: "
                                      "runs/encoder-ARCH-LOSS)")
    out: str | None = option(None, metavar="PATH",
                             help="weights file (default: LOG_DIR/encoder.pt)")
    resume: bool = option(False, help="continue from LOG_DIR/checkpoint.pt")
    ship: bool = option(False, help="write the package's default weights (and a val excerpt for "
                                    "its test) into the source checkout; refused for an "
                                    "installed package")


@dataclass
class EvalConfig:
    """``tactofind encoder eval``: the paper's identification protocol on a dataset split."""

    object_split: str = option("val", choices=SPLITS, aliases=("--split",),
                               help="the dataset's object split scored (default val)")
    candidates: list[int] = option(factory=lambda: [5], nargs="+", metavar="K",
                                   help="objects per trial (several values allowed: "
                                        "--candidates 5 3)")
    trials: int = option(500, help="identification trials per candidate count")
    weights: str | None = option(None, metavar="PATH",
                                 help="weights file (default: the shipped weights)")
    data: str = option(DEFAULT_DATA, metavar="DIR", help="dataset root")
    baseline: bool = option(False, help="score the radial-histogram matcher instead")
    seed: int = option(0, help="seed of the trials' draws")
    threads: int = option(1, help="torch CPU threads")
    json: bool = option(False, help="also print results as JSON")
