"""The SB3 callbacks of a training seed: the learning curve and the checkpoints, each run by
SB3's ``EveryNTimesteps``, and the progress bar.

``OnTheGrid`` is ``EveryNTimesteps`` with its triggers on the multiples of ``n_steps``: the
first step at or past each multiple calls the callback, so a run resumed at step s keeps the
schedule an uninterrupted run has (``EveryNTimesteps`` counts from the last trigger, and from 0
after a resume).
"""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback, EveryNTimesteps


class OnTheGrid(EveryNTimesteps):
    """``callback`` at the first step at or past every multiple of ``n_steps``."""

    def _on_training_start(self) -> None:
        self.last_time_trigger = self.num_timesteps // self.n_steps * self.n_steps
        super()._on_training_start()

    def _on_step(self) -> bool:
        if self.num_timesteps - self.last_time_trigger >= self.n_steps:
            self.last_time_trigger += self.n_steps
            return self._on_event()
        return True


class CurvePoint(BaseCallback):
    """Evaluate the agent on the curve seeds (development seeds from ``CURVE_SEED_START``,
    never the published evaluation seeds); ``record`` gets a (step, success, return) point,
    and a fresh run (an empty ``record``) its first point at the start of training."""

    def __init__(self, cfg, eval_env, record: list):
        super().__init__()
        self.cfg, self.eval_env, self.record = cfg, eval_env, record

    def _on_training_start(self) -> None:
        if not self.record:
            self._on_step()

    def _on_step(self) -> bool:
        from tactofind_policies.rl.harness import evaluate_episodes, summarize

        from tactofind_envs.seeds import CURVE_SEED_START

        cfg = self.cfg  # development seeds: only the final scores use the published ones
        episodes = evaluate_episodes(self.model, self.eval_env, cfg.curve_episodes,
                                     cfg.algo == "maskable_ppo", CURVE_SEED_START)
        summary = summarize(episodes, ())
        self.record.append((int(self.num_timesteps), summary["is_success"], summary["return"]))
        self.logger.record("curve/success_rate", summary["is_success"])
        self.logger.record("curve/return", summary["return"])
        return True


class SaveCheckpoint(BaseCallback):
    """Save the seed's checkpoint (``rl.checkpoints.SeedRun``) with the curve so far."""

    def __init__(self, run, curve: list):
        super().__init__()
        self.run, self.curve = run, curve

    def _on_step(self) -> bool:
        self.run.save(self.model, self.curve)
        return True


class ProgressBar(BaseCallback):
    """A tqdm bar over the seed's remaining env steps. SB3's own ``progress_bar=True`` needs
    ``rich``, which no extra installs; tqdm is the command line's one progress bar."""

    def __init__(self, desc: str):
        super().__init__()
        self.desc, self.bar = desc, None

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        total = self.locals["total_timesteps"] - self.model.num_timesteps
        self.bar = tqdm(total=total, desc=self.desc, unit="step")

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


def seed_callbacks(cfg, eval_env, curve: list, run, seed: int = 0) -> list:
    """The progress bar (``cfg.progress``), the curve every ``cfg.steps // cfg.curve_points``
    steps (none at 0 curve points) and, for a seed with a checkpoint folder, a checkpoint every
    ``cfg.checkpoint_every`` steps."""
    callbacks = [ProgressBar(f"{cfg.name} seed {seed}")] if cfg.progress else []
    if cfg.curve_points:
        every = max(1, cfg.steps // max(1, cfg.curve_points))
        callbacks.append(OnTheGrid(every, CurvePoint(cfg, eval_env, curve)))
    if run and cfg.checkpoint_every:
        callbacks.append(OnTheGrid(cfg.checkpoint_every, SaveCheckpoint(run, curve)))
    return callbacks
