"""`tactofind record`: episodes of a policy on a task, written as a Minari dataset (``[data]``).

    tactofind record --task TactoFind/Localize-v1 --policy scripted --episodes 10
    python -c "import minari; print(minari.load_dataset('tactofind/localize/scripted-v0'))"

Each episode's ``infos`` hold only ``action_masks`` (per observation, the valid actions;
all True in joint control: the env's own infos change keys at the end), as MaskablePPO
and the warm start (``tactofind_policies.rl.warm_start.minari_demonstrations``) read
them. The dataset holds the env spec (``gym.make`` keywords, world settings included, so
``dataset.recover_environment()`` rebuilds the env), the code permalink (package version and
commit) and reference scores for ``minari.get_normalized_score``: the mean returns of the
random policy (0) and of the scripted method (1) on the recorded seeds. Minari writes under
``MINARI_DATASETS_PATH`` (default ``~/.minari/datasets``); ``--out`` sets that root. The
flags are generated from ``RecordConfig`` (``tactofind_policies.options``).
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

from tactofind_policies.options import add_config_arguments, config_kwargs, option

POLICIES = ("scripted", "learned", "random")
CONTROLS = ("primitive", "joint")


class RandomPolicy:
    """Uniform over the valid primitive actions (``action_masks()``), or over the Box."""

    def __init__(self, env, seed: int):
        import numpy as np

        self.env, self.rng = env, np.random.default_rng(seed)
        env.action_space.seed(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        base = self.env.unwrapped
        if base.control != "primitive":
            return self.env.action_space.sample(), state
        return int(self.rng.choice(base.action_masks().nonzero()[0])), state


def make_policy(kind: str, env, task_id: str, seed: int = 0):
    """A ``predict()`` policy of ``kind`` (one of POLICIES) for ``env``."""
    from tactofind_policies import learned_policy, scripted_policy

    if kind == "scripted":
        return scripted_policy(env)
    if kind == "learned":
        return learned_policy(task_id, env.unwrapped.control)
    if kind == "random":
        return RandomPolicy(env, seed)
    raise ValueError(f"policy={kind!r} is not one of {POLICIES}")


def run_episode(env, policy, seed: int) -> float:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)``; returns its return."""
    if hasattr(policy, "reset"):
        policy.reset()
    obs, _ = env.reset(seed=seed)
    masked = getattr(policy, "masked", False)
    total = 0.0
    while True:
        masks = {"action_masks": env.unwrapped.action_masks()} if masked else {}
        action, _ = policy.predict(obs, **masks)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        if terminated or truncated:
            return total


def record_episode(env, policy, seed: int, episode_id: int):
    """One episode as a Minari ``EpisodeBuffer``: observations (one more than actions),
    actions, rewards, terminations, truncations and ``infos["action_masks"]``."""
    import numpy as np
    from minari.data_collector import EpisodeBuffer

    if hasattr(policy, "reset"):
        policy.reset()
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    steps = {"obs": [obs], "masks": [base.action_masks()], "actions": [], "rewards": [],
             "terminated": [], "truncated": []}
    masked = getattr(policy, "masked", False)
    while True:
        masks = {"action_masks": steps["masks"][-1]} if masked else {}
        action, _ = policy.predict(obs, **masks)
        obs, reward, terminated, truncated, _ = env.step(action)
        for key, value in (("obs", obs), ("masks", base.action_masks()), ("actions", action),
                           ("rewards", float(reward)), ("terminated", terminated),
                           ("truncated", truncated)):
            steps[key].append(value)
        if terminated or truncated:
            break
    return EpisodeBuffer(
        id=episode_id, seed=seed,
        observations={k: np.stack([o[k] for o in steps["obs"]]) for k in steps["obs"][0]},
        actions=np.stack([np.asarray(a, env.action_space.dtype) for a in steps["actions"]]),
        rewards=steps["rewards"], terminations=steps["terminated"],
        truncations=steps["truncated"], infos={"action_masks": np.stack(steps["masks"])})


def reference_scores(task_id: str, env_kwargs: dict, seeds: range) -> dict[str, float]:
    """Mean returns of the random policy and of the scripted method on ``seeds``."""
    import gymnasium as gym

    env = gym.make(task_id, **env_kwargs)
    scores = {}
    for kind in ("random", "scripted"):
        policy = make_policy(kind, env, task_id, seeds.start)
        scores[kind] = sum(run_episode(env, policy, s) for s in seeds) / len(seeds)
    env.close()
    return scores


def code_permalink() -> str:
    """The code that wrote a dataset: package version and commit."""
    from tactofind.bench.provenance import commit
    from tactofind.cli import package_version

    return f"tactofind {package_version()}, commit {commit()}"


def default_dataset_id(task_id: str, policy: str) -> str:
    """``TactoFind/Localize-v1``, scripted -> ``tactofind/localize/scripted-v0``."""
    task = task_id.split("/", 1)[-1].rsplit("-v", 1)[0].lower()
    return f"tactofind/{task}/{policy}-v0"


def record(task_id: str, policy: str = "scripted", episodes: int = 10, seed: int = 0,
           env_kwargs: dict | None = None, dataset_id: str | None = None,
           reference_episodes: int = 5, description: str | None = None):
    """Record ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) of ``policy`` on
    ``task_id`` made with ``env_kwargs``; returns the ``minari.MinariDataset``."""
    import gymnasium as gym

    import tactofind_envs  # noqa: F401  (registers the ids)
    from tactofind_envs.extras import import_extra

    minari = import_extra("minari", "data")
    env_kwargs = dict(env_kwargs or {})
    dataset_id = dataset_id or default_dataset_id(task_id, policy)
    env = gym.make(task_id, **env_kwargs)
    actor = make_policy(policy, env, task_id, seed)
    episodes_data = [record_episode(env, actor, seed + i, i) for i in range(episodes)]
    scores = reference_scores(task_id, env_kwargs, range(seed, seed + max(1, reference_episodes)))
    with warnings.catch_warnings():  # the recording person's name and email are not known here
        warnings.filterwarnings("ignore", "`author", UserWarning)
        dataset = minari.create_dataset_from_buffers(
            dataset_id, episodes_data, env, algorithm_name=f"tactofind {policy} policy",
            code_permalink=code_permalink(), eval_env=env.spec,
            ref_min_score=scores["random"], ref_max_score=scores["scripted"],
            num_episodes_average_score=max(1, reference_episodes),
            description=description or (
                f"{episodes} episodes of the {policy} policy on {task_id} with {env_kwargs} "
                f"(seeds {seed}..{seed + episodes - 1}); reference scores: random "
                f"{scores['random']:.3f}, scripted {scores['scripted']:.3f}"))
    env.close()
    return dataset


def env_keywords(pairs: list[str] | None) -> dict:
    """``["KEY=VALUE", ...]`` as ``gym.make`` keywords, each value read as JSON when it parses
    (numbers, booleans, lists), else kept as text; ValueError naming ``--env-kwarg``."""
    keywords = {}
    for text in pairs or ():
        key, sep, value = text.partition("=")
        if not sep or not key:
            raise ValueError(f"--env-kwarg wants KEY=VALUE, got {text!r}")
        try:
            keywords[key] = json.loads(value)
        except json.JSONDecodeError:
            keywords[key] = value
    return keywords


@dataclass
class RecordConfig:
    """``tactofind record``: which task and policy, how many episodes, and where they go."""

    task: str = option("TactoFind/Localize-v1", help="the registered task id")
    policy: str = option("scripted", choices=POLICIES,
                         help="the scripted method, the shipped learned agent or random valid "
                              "actions (default scripted)")
    episodes: int = option(10, help="episodes to record")
    seed: int = option(0, help="the first episode's reset seed; the next ones count up")
    control: str = option("primitive", choices=CONTROLS,
                          help="the env's control mode (default primitive)")
    env_kwarg: list[str] = option(factory=list, action="append", metavar="KEY=VALUE",
                                  cli_default=None, to_field=lambda pairs: list(pairs or ()),
                                  help="a gym.make keyword (a world setting, num_objects, ...; "
                                       "the value read as JSON where it parses); repeat it")
    dataset_id: str | None = option(None, help="the Minari dataset id (default "
                                               "tactofind/<task>/<policy>-v0)")
    reference_episodes: int = option(5, help="episodes of the random and the scripted policy "
                                             "for the reference scores")
    out: str | None = option(None, metavar="DIR",
                             help="the Minari datasets root (default $MINARI_DATASETS_PATH, "
                                  "else ~/.minari/datasets)")


def add_subcommand(subparsers) -> None:
    """Add ``record``, its flags generated from ``RecordConfig``."""
    parser = subparsers.add_parser("record", help="record episodes as a Minari dataset",
                                   description=__doc__.splitlines()[0])
    add_config_arguments(parser, RecordConfig)
    parser.set_defaults(func=run)


def run(args) -> int:
    try:  # every flag checked before anything changes: the environment, the datasets root
        cfg = RecordConfig(**config_kwargs(RecordConfig, args))
        env_kwargs = {"control": cfg.control, **env_keywords(cfg.env_kwarg)}
    except ValueError as error:
        raise SystemExit(f"tactofind record: {error}") from None
    if cfg.out is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(cfg.out).resolve())
    dataset = record(cfg.task, cfg.policy, cfg.episodes, cfg.seed, env_kwargs,
                     cfg.dataset_id, cfg.reference_episodes)
    meta = dataset.storage.metadata
    print(f"wrote {meta['dataset_id']}: {dataset.total_episodes} episodes, "
          f"{dataset.total_steps} steps; reference scores {meta['ref_min_score']:.3f} (random), "
          f"{meta['ref_max_score']:.3f} (scripted); under {dataset.storage.data_path.parent}")
    return 0
