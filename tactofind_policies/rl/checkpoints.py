"""Checkpoints of one training seed, so a run stopped at any point resumes where it was.

A seed's folder ``<log_dir>/checkpoints/<run name>_s<seed>/`` holds ``config.json`` (what the
checkpoint must match to be resumed: ``RLConfig.identity()``), ``checkpoint.zip`` (the SB3
model, its optimizer and step count), ``progress.json`` (steps, wall time), ``replay.pkl``
(SAC's replay buffer), ``curve.json`` (the learning curve so far), ``warm_start.json`` (the
behaviour cloning before RL, when the run has one) and, once the seed is trained
and evaluated, ``result.json``. Every file is written to a temporary name and renamed, so a kill
mid-save leaves the previous checkpoint.

A resumed run continues the step count, the optimizer and the replay buffer; the env and the
sampling RNG restart, so it is not bit-identical to an uninterrupted run.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from tactofind_envs.atomic import atomic_write


class SeedRun:
    """The checkpoint folder of one training seed (see the module)."""

    def __init__(self, log_dir: str, run_name: str, seed: int, identity: dict):
        self.dir = Path(log_dir) / "checkpoints" / f"{run_name}_s{seed}"
        self.identity = json.loads(json.dumps(identity, default=str))
        self.prior_wall = 0.0  # training seconds before this process resumed
        self.started = time.perf_counter()

    def elapsed(self) -> float:
        """Training wall time so far, across resumes (s)."""
        return self.prior_wall + time.perf_counter() - self.started

    @property
    def model_path(self) -> Path:
        return self.dir / "checkpoint.zip"

    def _check(self) -> None:
        path = self.dir / "config.json"
        if not path.exists():
            return
        stored = json.loads(path.read_text())
        if stored != self.identity:
            changed = sorted(k for k in set(stored) | set(self.identity)
                             if stored.get(k) != self.identity.get(k))
            raise ValueError(f"{self.dir} holds a checkpoint of a different run (differs in "
                             f"{changed}); remove the folder or use another --log-dir")

    def result(self) -> dict | None:
        """The finished seed's result, if it has one."""
        self._check()
        path = self.dir / "result.json"
        return json.loads(path.read_text()) if path.exists() else None

    def load(self, algo, env) -> tuple[object, list] | None:
        """(model, curve) from the last checkpoint, or None when there is none."""
        self._check()
        if not self.model_path.exists():
            return None
        model = algo.load(self.model_path, env=env, device="cpu")
        replay = self.dir / "replay.pkl"
        if replay.exists() and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(replay)
        curve_path = self.dir / "curve.json"
        curve = [tuple(p) for p in json.loads(curve_path.read_text())] if curve_path.exists() else []
        progress = self.dir / "progress.json"
        if progress.exists():
            self.prior_wall = float(json.loads(progress.read_text())["wall"])
        self.started = time.perf_counter()
        return model, curve

    def save(self, model, curve: list) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        atomic_write(self.dir / "config.json", json.dumps(self.identity, indent=1) + "\n")
        _save_renamed(model.save, self.model_path)
        if hasattr(model, "save_replay_buffer"):
            _save_renamed(model.save_replay_buffer, self.dir / "replay.pkl")
        atomic_write(self.dir / "curve.json", json.dumps(curve) + "\n")
        atomic_write(self.dir / "progress.json", json.dumps(
            {"steps": int(model.num_timesteps), "wall": self.elapsed()}) + "\n")

    def save_note(self, name: str, value: dict) -> None:
        """A record about this seed's training (``<name>.json``), kept across resumes."""
        self.dir.mkdir(parents=True, exist_ok=True)
        atomic_write(self.dir / f"{name}.json", json.dumps(value, default=float) + "\n")

    def note(self, name: str) -> dict | None:
        path = self.dir / f"{name}.json"
        return json.loads(path.read_text()) if path.exists() else None

    def save_result(self, result: dict) -> None:
        atomic_write(self.dir / "result.json", json.dumps(result, default=float) + "\n")


def _save_renamed(save, path: Path) -> None:
    """``save(tmp)`` then rename onto ``path`` (SB3 appends .zip/.pkl to names without one)."""
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    save(tmp)
    os.replace(tmp, path)
