"""The configuration of a ``tactofind bench rl`` run, light enough for the command line.

``RLConfig`` and the names its fields take (tasks, algorithms, control modes, vector envs,
similarity matchers, agent actions) live here, apart from the training code
(``tactofind_policies.rl.harness``, which re-exports them), so that ``tactofind bench rl --help``
builds its flags without importing torch, Stable-Baselines3 or the env wrappers.
"""

from __future__ import annotations

from dataclasses import dataclass

from tactofind_envs.seeds import EVAL_SEED_START  # evaluation scenes: never a training reset
from tactofind_envs.splits import SPLITS as OBJECT_SPLITS
from tactofind_envs.world import FIDELITIES
from tactofind_policies.options import option
from tactofind_policies.rl.teachers import runs_with_a_teacher, teacher_of

ALGOS = ("ppo", "maskable_ppo", "sac")
CONTROLS = ("primitive", "joint")
TASKS = ("Localize-v1", "Identify-v1", "Grasp-v1", "Retrieve-v1")
VEC_ENVS = ("subproc", "dummy")
MATCHERS = ("histogram", "encoder")  # rl.features: the candidate_similarity feature's matchers
ACTIONS = ("env", "candidate")  # the env's own action space or rl.candidate_tapping's


@dataclass
class RLConfig:
    """One benchmark run: an algorithm on a task, trained with ``len(seeds)`` seeds."""

    task: str = option("Localize-v1", help="the task",
                       choices=TASKS + tuple(f"TactoFind/{t}" for t in TASKS))
    algo: str = option("ppo", help="the SB3 algorithm", choices=ALGOS)
    control: str = option("primitive", help="the action space", choices=CONTROLS)
    steps: int = option(4096, help="env steps per training seed")
    seeds: tuple = option((0, 1, 2), help="training seeds 0..N-1", metavar="N",
                          from_field=len, to_field=lambda n: tuple(range(n)))
    eval_episodes: int = option(20, help="seeded evaluation episodes (rounded up to a multiple "
                                         "of --n-envs)")
    n_envs: int = option(2, help="vector env workers per seed")
    vec_env: str = option("subproc", choices=VEC_ENVS,
                          help="envs in worker processes (SubprocVecEnv), or all in the training "
                               "process (dummy: fast envs, where the batched policy forward "
                               "pass is the cost, not the env)")
    curve_points: int = option(5, help="periodic evaluations during training, plus one at step "
                                       "0 (0: none)")
    curve_episodes: int = option(6, help="episodes per periodic evaluation")
    object_set: str | None = option(None, help="'primitives' (5 quick shapes), a mesh folder, "
                                               "or omit for the mesh set")
    max_episode_steps: int | None = option(None, help="the episode's step limit (default: the "
                                                      "registered one)")
    env_kwargs: dict = option(factory=dict, metavar="JSON",
                              help="env keywords for training and evaluation, e.g. "
                                   "'{\"success_reward\": 2.0}' (the scripted reference gets "
                                   "them too)")
    fidelity: str = option("physics", choices=FIDELITIES,
                           help="the world agents train in (kinematic: the fast twin)")
    eval_fidelity: str = option("physics", choices=FIDELITIES,
                                help="the world learned and scripted policies are evaluated in")
    eval_object_split: str = option("val", choices=OBJECT_SPLITS,
                                    help="mesh set split learned and scripted policies are "
                                         "evaluated on (val: novel objects, never in the touch "
                                         "encoder's or the agents' training; train: the "
                                         "objects they trained on); other object sets: ignored")
    eval_seed_base: int = option(EVAL_SEED_START, flag="--eval-seed-start",
                                 help="evaluation episode i is the reset with this seed + i")
    hyperparams: dict = option(factory=dict, metavar="JSON",
                               help="algorithm settings over the defaults, e.g. "
                                    "'{\"n_epochs\": 10}'")
    similarity: str = option("histogram", choices=MATCHERS,
                             help="matcher of the candidate_similarity feature (Identify, "
                                  "Retrieve; rl.features)")
    actions: str = option("env", choices=ACTIONS,
                          help="candidate: Identify-v1 agents choose which candidate to tap "
                               "and when to declare, the paper's rule picks the level "
                               "(rl.candidate_tapping)")
    warm_start: int = option(0, metavar="EPISODES",
                             help="clone the scripted method on this many demonstration "
                                  "episodes before RL (rl.warm_start): "
                                  + runs_with_a_teacher())
    keep_clone: float = option(0.0, metavar="WEIGHT",
                               help="with --warm-start: keep cloning the demonstrations during "
                                    "RL at this weight x the learning rate, halving every 200k "
                                    "steps (DAPG; rl.warm_start)")
    log_dir: str | None = option("runs", help="TensorBoard log folder ('' for none)",
                                 from_field=lambda v: v or "", to_field=lambda v: v or None)
    checkpoint_every: int = option(0, cli_default=50_000,
                                   help="env steps between checkpoints in --log-dir (a rerun "
                                        "resumes; 0: none)")
    verbose: int = option(0, help="SB3's verbosity")
    progress: bool = option(True, help="a progress bar per seed")

    def __post_init__(self):
        if self.task.startswith("TactoFind/"):
            self.task = self.task.split("/", 1)[1]
        if self.task not in TASKS:
            raise ValueError(f"task={self.task!r} is not one of {TASKS}")
        if self.algo not in ALGOS:
            raise ValueError(f"algo={self.algo!r} is not one of {ALGOS}")
        if self.control not in CONTROLS:
            raise ValueError(f"control={self.control!r} is not one of {CONTROLS}")
        if self.algo == "maskable_ppo" and self.control != "primitive":
            raise ValueError("algo='maskable_ppo' needs control='primitive' (action masks)")
        if self.algo == "sac" and self.control != "joint":
            raise ValueError("algo='sac' needs control='joint' (continuous Box actions)")
        for name in ("fidelity", "eval_fidelity"):
            if getattr(self, name) not in FIDELITIES:
                raise ValueError(f"{name}={getattr(self, name)!r} is not one of {FIDELITIES}")
        if self.eval_object_split not in OBJECT_SPLITS:
            raise ValueError(f"eval_object_split={self.eval_object_split!r} is not one of "
                             f"{OBJECT_SPLITS}")
        if self.similarity not in MATCHERS:
            raise ValueError(f"similarity={self.similarity!r} is not one of {MATCHERS}")
        if self.actions not in ACTIONS:
            raise ValueError(f"actions={self.actions!r} is not one of {ACTIONS}")
        if self.actions == "candidate" and (self.task != "Identify-v1" or self.control != "primitive"):
            raise ValueError("actions='candidate' is for Identify-v1 in primitive control, "
                             f"not {self.task} in {self.control} control")
        if self.warm_start < 0 or (self.warm_start and not self.has_teacher):
            raise ValueError(f"warm_start={self.warm_start}: demonstration episodes (>= 0) "
                             f"need a teacher: {runs_with_a_teacher()}")
        if self.keep_clone < 0 or (self.keep_clone and not self.warm_start):
            raise ValueError(f"keep_clone={self.keep_clone}: a cloning weight (>= 0) kept "
                             "during RL needs the warm start's demonstrations (warm_start > 0)")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env={self.vec_env!r} is not one of {VEC_ENVS}")
        if self.steps < 1 or self.n_envs < 1 or self.eval_episodes < 1:
            raise ValueError("steps, n_envs and eval_episodes must be positive")
        self.seeds = tuple(int(s) for s in self.seeds)
        # Whole evaluation rounds: one episode per worker per evaluate_policy call.
        self.eval_episodes = -(-self.eval_episodes // self.n_envs) * self.n_envs
        self.curve_episodes = -(-self.curve_episodes // self.n_envs) * self.n_envs

    @property
    def has_teacher(self) -> bool:
        """Is there a scripted teacher to clone (rl.teachers)?"""
        return teacher_of(self) is not None

    @property
    def env_id(self) -> str:
        return f"TactoFind/{self.task}"

    @property
    def name(self) -> str:
        return f"rl_{self.task.split('-')[0].lower()}_{self.control}_{self.algo}"

    def identity(self) -> dict:
        """What a checkpoint must match to be resumed (budgets and evaluation may change)."""
        keep = ("task", "algo", "control", "n_envs", "object_set", "max_episode_steps",
                "env_kwargs", "fidelity", "hyperparams", "similarity", "actions", "warm_start",
                "keep_clone")
        identity = {k: getattr(self, k) for k in keep}
        for key, default in (("actions", "env"), ("warm_start", 0), ("keep_clone", 0.0)):
            if identity[key] == default:  # checkpoints written before the field still resume
                del identity[key]
        return identity
