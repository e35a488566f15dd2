"""Train Stable-Baselines3 agents on a TactoFind task and score them against the scripted policy.

``train_and_evaluate(RLConfig(...))`` trains one agent per training seed on vectorized envs
(``SubprocVecEnv``, forkserver, one worker per core), logs to TensorBoard under ``runs/``,
evaluates periodically for the learning curve, and finally scores the learned agents and the
scripted reference policy on the same seeded evaluation episodes: episode ``i`` is the env reset
with seed ``EVAL_SEED_START + i`` (``VecEnv.seed`` before each ``evaluate_policy`` call, one
episode per worker), so both policies face the same scenes. Joint-control agents are compared
with the scripted policy run in primitive control on those same seeds (same scenes: the reset
does not depend on the control mode).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import time

import gymnasium as gym
import numpy as np

from tactofind_envs.seeds import EVAL_SEED_START  # evaluation scenes: never a training reset
from tactofind_policies.rl.config import (  # noqa: F401  (re-exported: their home is rl.config)
    ACTIONS,
    ALGOS,
    CONTROLS,
    MATCHERS,
    TASKS,
    VEC_ENVS,
    RLConfig,
)

FORKSERVER_PRELOAD = ("stable_baselines3.common.vec_env", "tactofind_envs.tasks.retrieve",
                      "tactofind_policies.rl.harness")
# The metrics each task reports in its final info (SI units), as table columns.
METRICS = {
    "Localize-v1": ("center_error", "displacement", "probes"),
    "Identify-v1": ("successful_taps", "taps", "displacement"),
    "Grasp-v1": ("lift", "displacement"),
    "Retrieve-v1": ("center_error", "successful_taps", "probes", "displacement"),
}


# -- environments ---------------------------------------------------------------------------
def make_env(env_id: str, control: str, object_set=None, max_episode_steps=None,
             similarity: str = "histogram", actions: str = "env", **kwargs):
    """A task env (vector envs get their episode stats from VecMonitor in the main process):
    in primitive control with the agent's features (rl.features) and, with
    ``actions="candidate"``, its candidate-level actions (rl.candidate_tapping)."""
    import tactofind_envs  # noqa: F401  (registers the ids in worker processes)
    from tactofind_policies.rl.candidate_tapping import wrap_actions
    from tactofind_policies.rl.features import wrap_features

    if object_set is not None:
        kwargs["object_set"] = object_set
    env = gym.make(env_id, control=control, max_episode_steps=max_episode_steps, **kwargs)
    if control != "primitive":
        return env
    return wrap_actions(wrap_features(env, env_id, similarity), env_id, actions)


class _EnvFactory:
    """Picklable env constructor for SubprocVecEnv workers."""

    def __init__(self, env_id, control, object_set, max_episode_steps, similarity, actions,
                 kwargs):
        self.args = (env_id, control, object_set, max_episode_steps, similarity, actions)
        self.kwargs = dict(kwargs)

    def __call__(self):
        return make_env(*self.args, **self.kwargs)


def env_factory(cfg: RLConfig, control: str | None = None, fidelity: str = "physics",
                actions: str | None = None, evaluation: bool = False) -> _EnvFactory:
    """A constructor of the run's env in this world (``control`` and ``actions``: default the
    config's; the scripted reference passes actions="env"); an ``evaluation`` env draws the
    mesh set's ``cfg.eval_object_split`` objects."""
    kwargs = _env_kwargs(cfg, evaluation)
    if fidelity != "physics":
        kwargs["fidelity"] = fidelity
    return _EnvFactory(cfg.env_id, control or cfg.control, cfg.object_set,
                       cfg.max_episode_steps, cfg.similarity, actions or cfg.actions, kwargs)


def make_vec(cfg: RLConfig, control: str | None = None, n_envs: int | None = None,
             fidelity: str = "physics", actions: str | None = None, evaluation: bool = False):
    """The run's vector env of ``n_envs`` (default the config's) ``env_factory`` envs."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    n = cfg.n_envs if n_envs is None else n_envs
    factory = env_factory(cfg, control, fidelity, actions, evaluation)
    if n == 1 or cfg.vec_env == "dummy":
        return VecMonitor(DummyVecEnv([factory] * n))
    # The forkserver imports the heavy modules once; each worker forks from it ready to run.
    multiprocessing.set_forkserver_preload(list(FORKSERVER_PRELOAD))
    return VecMonitor(SubprocVecEnv([factory] * n, start_method="forkserver"))


# -- agents ---------------------------------------------------------------------------------
REAL_BUDGET = 100_000  # steps from which the long-run settings apply


def default_hyperparams(cfg: RLConfig) -> dict:
    """Small budgets: short rollouts, so a few thousand steps give several updates. Real
    budgets (>= REAL_BUDGET steps): rollouts of 2048 steps in all, minibatches of 256, as
    usual for PPO on control tasks; SAC keeps one gradient step per env step."""
    real = cfg.steps >= REAL_BUDGET
    if cfg.algo == "sac":
        return dict(learning_rate=3e-4, buffer_size=min(cfg.steps, 1_000_000),
                    learning_starts=1000 if not real else 5000, batch_size=128 if not real else 256,
                    train_freq=1, gradient_steps=1, gamma=0.98,
                    policy_kwargs=dict(net_arch=[128, 128]))
    primitive = cfg.control == "primitive"
    if real:
        return dict(n_steps=max(64, 2048 // cfg.n_envs), batch_size=256,
                    n_epochs=5 if primitive else 10, learning_rate=3e-4, gamma=0.99,
                    gae_lambda=0.95, ent_coef=0.01 if primitive else 0.0)
    rollout = 512 if cfg.control == "joint" else 64  # per worker
    return dict(n_steps=rollout, batch_size=64 if primitive else 128, n_epochs=5,
                learning_rate=3e-4, gamma=0.99, ent_coef=0.01 if primitive else 0.0)


def algorithm(name: str):
    """The SB3 class of an algorithm name in ALGOS."""
    if name == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        return MaskablePPO
    if name == "sac":
        from stable_baselines3 import SAC

        return SAC
    from stable_baselines3 import PPO

    return PPO


def make_agent(cfg: RLConfig, env, seed: int):
    params = {**default_hyperparams(cfg), **cfg.hyperparams}
    return algorithm(cfg.algo)("MultiInputPolicy", env, seed=seed, verbose=cfg.verbose,
                               device="cpu", tensorboard_log=cfg.log_dir, **params)


# -- evaluation -----------------------------------------------------------------------------
def evaluate_episodes(policy, vec_env, episodes: int, masked: bool = False,
                      seed_base: int = EVAL_SEED_START) -> list[dict]:
    """Score ``policy`` on episodes seeded ``seed_base + i``, i < episodes (a multiple of the
    number of workers); returns one dict per episode: return, length, is_success, metrics."""
    if masked:
        from sb3_contrib.common.maskable.evaluation import evaluate_policy
    else:
        from stable_baselines3.common.evaluation import evaluate_policy
    n = vec_env.num_envs
    out: list[dict] = []
    for start in range(0, episodes, n):
        vec_env.seed(seed_base + start)  # worker w's next reset: seed_base + start + w
        finals: dict[int, dict] = {}

        def grab(local, _globals, finals=finals):
            i = local["i"]
            if local["done"] and i not in finals:
                finals[i] = dict(local["info"])

        if hasattr(policy, "reset"):
            policy.reset()
        returns, lengths = evaluate_policy(policy, vec_env, n_eval_episodes=n, deterministic=True,
                                           return_episode_rewards=True, callback=grab, warn=False)
        # evaluate_policy lists episodes in the order they end; match them to workers by info.
        for w in range(n):
            info = finals.get(w, {})
            ep = info.get("episode", {})
            out.append({"seed": seed_base + start + w, "return": float(ep.get("r", np.nan)),
                        "length": int(ep.get("l", 0)), "is_success": bool(info.get("is_success", False)),
                        **{k: _scalar(info.get(k)) for k in _all_metrics()}})
        del returns, lengths
    return out


def _all_metrics():
    return sorted({m for ms in METRICS.values() for m in ms})


def _scalar(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def summarize(episodes: list[dict], keys) -> dict:
    """Per-key means over episodes (NaN-aware)."""
    out = {}
    for key in ("is_success", "return", "length", *keys):
        vals = np.array([e[key] for e in episodes], float)
        out[key] = float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")
    return out


# -- the whole run --------------------------------------------------------------------------
def train_seed(job: tuple) -> dict:
    """Train and evaluate one seed: ``job = (cfg, seed)``; one unit of a parallel job (its own
    vector envs, one torch thread), so seeds can run on worker processes or Ray tasks. With a
    ``log_dir`` the seed checkpoints there every ``checkpoint_every`` steps and resumes from
    its last checkpoint (``tactofind_policies.rl.checkpoints``); a finished seed is not rerun."""
    import torch

    from tactofind_policies.rl.callbacks import seed_callbacks
    from tactofind_policies.rl.checkpoints import SeedRun

    cfg, seed = job
    torch.set_num_threads(1)  # the SubprocVecEnv workers use the other cores
    run = SeedRun(cfg.log_dir, cfg.name, seed, cfg.identity()) if cfg.log_dir else None
    done = run.result() if run else None
    if done is not None and done.get("steps") == cfg.steps and \
            len(done["learned"]) == cfg.eval_episodes and \
            done.get("eval_object_split", "train") == cfg.eval_object_split:
        return done
    t0 = time.perf_counter()
    env = make_vec(cfg, fidelity=cfg.fidelity)
    eval_env = make_vec(cfg, fidelity=cfg.eval_fidelity, evaluation=True)
    try:
        resumed = run.load(algorithm(cfg.algo), env) if run else None
        model, curve = resumed if resumed else (make_agent(cfg, env, seed), [])
        callbacks = []
        if cfg.warm_start and (not resumed or cfg.keep_clone):
            from tactofind_policies.rl import warm_start as ws

            # Demonstrations come from fixed seeds: a resumed run regenerates the same ones.
            data = ws.teacher_data(cfg, cfg.warm_start, gamma=float(model.gamma))
            if not resumed:
                cloned = ws.behaviour_clone(model, data)
                if run:
                    run.save_note("warm_start", cloned)
            if cfg.keep_clone:
                callbacks.append(ws.keep_clone_callback(data, cfg.keep_clone, seed=seed))
        callbacks += seed_callbacks(cfg, eval_env, curve, run, seed)
        remaining = cfg.steps - int(model.num_timesteps)
        if remaining > 0:
            model.learn(remaining, callback=callbacks, tb_log_name=f"{cfg.name}_s{seed}",
                        reset_num_timesteps=resumed is None)
        if run:
            run.save(model, curve)
        learned = evaluate_episodes(model, eval_env, cfg.eval_episodes,
                                    cfg.algo == "maskable_ppo", cfg.eval_seed_base)
    finally:
        env.close()
        eval_env.close()
    result = {"seed": seed, "steps": cfg.steps, "curve": curve, "learned": learned,
              "eval_object_split": cfg.eval_object_split,
              "warm_start": run.note("warm_start") if run else None,
              "train_wall": run.elapsed() if run else time.perf_counter() - t0,
              "model": str(run.model_path) if run else None}
    if run:
        run.save_result(result)
    return result


def evaluate_scripted(cfg: RLConfig) -> list[dict]:
    """The scripted policy (primitive control) on the evaluation seeds of the learned agents,
    in the world they are evaluated in (``cfg.eval_fidelity``)."""
    from tactofind_policies import scripted_policy

    layout = gym.make(cfg.env_id, control="primitive", **_object_kwargs(cfg, evaluation=True))
    policy = scripted_policy(layout)
    layout.close()
    eval_env = make_vec(cfg, control="primitive", fidelity=cfg.eval_fidelity, actions="env",
                        evaluation=True)
    try:
        return evaluate_episodes(policy, eval_env, cfg.eval_episodes, seed_base=cfg.eval_seed_base)
    finally:
        eval_env.close()


def evaluate_joint_teacher(cfg: RLConfig) -> list[dict]:
    """Joint-control Grasp-v1: the scripted grasp as setpoint deltas (the warm start's
    teacher, tactofind_policies.joint_grasp) on the evaluation seeds of the learned agents."""
    from tactofind_policies.joint_grasp import JointCagingGraspPolicy

    eval_env = make_vec(cfg, control="joint", evaluation=True)
    try:
        return evaluate_episodes(JointCagingGraspPolicy(), eval_env, cfg.eval_episodes,
                                 seed_base=cfg.eval_seed_base)
    finally:
        eval_env.close()


def _serial_map(fn, items):
    for i, item in enumerate(items):
        yield i, fn(item)


def train_and_evaluate(cfg: RLConfig, map_fn=None) -> dict:
    """Train every seed, evaluate learned and scripted policies; returns the results dict
    (config, per-seed learned episodes, scripted episodes, curves, wall time).

    ``map_fn(fn, items)`` yields ``(index, fn(items[index]))`` in any order; the default runs
    the seeds one after another here. The application passes a process pool's or Ray's
    ``imap_unordered`` (``tactofind.jobs``): one unit per training seed."""
    start = time.perf_counter()
    results = {"config": dataclasses.asdict(cfg), "learned": {}, "curves": {}, "train_wall": {},
               "models": {}}
    jobs = [(cfg, seed) for seed in cfg.seeds]
    done = {}
    for i, out in (map_fn or _serial_map)(train_seed, jobs):
        done[jobs[i][1]] = out
    for seed in cfg.seeds:  # in seed order, whatever order the units finished in
        results["train_wall"][seed] = done[seed]["train_wall"]
        results["curves"][seed] = done[seed]["curve"]
        results["learned"][seed] = done[seed]["learned"]
        results["models"][seed] = done[seed].get("model")
    results["scripted"] = evaluate_scripted(cfg)
    if cfg.task == "Grasp-v1" and cfg.control == "joint":
        results["scripted_joint"] = evaluate_joint_teacher(cfg)
    results["metrics"] = METRICS[cfg.task]
    results["wall"] = time.perf_counter() - start
    return results


def _env_kwargs(cfg: RLConfig, evaluation: bool = False) -> dict:
    """The run's env keywords but its object set (an evaluation env: the evaluation split of
    the mesh set)."""
    kwargs = dict(cfg.env_kwargs)
    if evaluation and cfg.object_set is None:
        kwargs["object_split"] = cfg.eval_object_split
    return kwargs


def _object_kwargs(cfg: RLConfig, evaluation: bool = False) -> dict:
    """The run's env keywords with its object set."""
    kwargs = _env_kwargs(cfg, evaluation)
    if cfg.object_set is not None:
        kwargs["object_set"] = cfg.object_set
    return kwargs


def learned_rows(results: dict) -> dict:
    """Per-seed summaries of the learned agents (means over each seed's eval episodes)."""
    return {seed: summarize(eps, results["metrics"]) for seed, eps in results["learned"].items()}
