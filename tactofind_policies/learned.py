"""Shipped learned agents behind the same ``predict()`` as the scripted policies.

``learned_policy(task_id, control="primitive")`` loads the agent shipped for that task
(``tactofind_policies/agents/<task>_<control>.zip``, trained by ``tactofind bench rl``; its
``.json`` beside it says how: algorithm, steps, seeds, fidelity, commit) and returns an object
with Stable-Baselines3's ``predict(observation, state, episode_start, deterministic)``, so
``evaluate_policy`` scores learned and scripted policies with the same code. Like the scripted
policies it reads observations only, never the simulator's state. A MaskablePPO agent takes
the action mask its caller passes (``predict(..., action_masks=env.action_masks())``, as
sb3-contrib's evaluation and ``tactofind retrieve`` do; the env computes it from the task's
memory: probed cells, clusters, whether a candidate's last tap touched), else the mask the
observation implies (Localize-v1's probed cells). The Retrieve-v1 agent needs the env's mask:
without it, it picks actions that are no-ops and runs into the time limit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tactofind_envs.atomic import atomic_path, atomic_write
from tactofind_policies.rl.features import KEY

AGENTS_DIR = Path(__file__).with_name("agents")


def agent_path(task_id: str, control: str = "primitive") -> Path:
    task = task_id.split("/")[-1].split("-")[0].lower()
    return AGENTS_DIR / f"{task}_{control}.zip"


def shipped_agents() -> list[str]:
    """Names of the shipped agents (``<task>_<control>``)."""
    return sorted(p.stem for p in AGENTS_DIR.glob("*.zip"))


def observation_mask(obs: dict, n_actions: int) -> np.ndarray | None:
    """The action mask an observation implies, where it implies one: Localize-v1's unprobed
    cells and its done action (``probed`` then one more action). None otherwise (every action
    is valid; invalid macro actions are cheap no-ops)."""
    probed = obs.get("probed")
    if probed is None or np.shape(probed)[-1] + 1 != n_actions:
        return None
    probed = np.asarray(probed) > 0.5
    done = np.ones(probed.shape[:-1] + (1,), bool)
    return np.concatenate([~probed, done], axis=-1)


def save_for_inference(source: str | Path, path: Path, algo: str) -> Path:
    """``source``'s model saved to ``path`` with a fresh optimizer: the shipped agents act,
    and Adam's moments would double a zip (a 256 x 256 Retrieve-v1 agent: 10.3 MB, 3.4 MB
    without). Training on from a shipped agent restarts Adam's statistics."""
    from tactofind_policies.rl.harness import algorithm

    model = algorithm(algo).load(str(source), device="cpu")
    policy = model.policy
    policy.optimizer = policy.optimizer_class(policy.parameters(), lr=model.lr_schedule(1),
                                              **policy.optimizer_kwargs)
    with atomic_path(path) as tmp:
        model.save(tmp)
    return path


def ship_agent(results: dict, measured_at: str, seed: int | None = None) -> Path:
    """Copy a trained seed's model (``tactofind bench rl`` results; default: the first
    training seed, not the best one, so the choice does not peek at evaluation) into the
    agents folder with its ``.json``: how it was trained and how it scored."""
    from tactofind_policies.rl.harness import summarize

    cfg = results["config"]
    seed = cfg["seeds"][0] if seed is None else seed
    source = results.get("models", {}).get(seed) or results.get("models", {}).get(str(seed))
    if not source or not Path(source).exists():
        raise FileNotFoundError(f"no saved model for training seed {seed} (run with a --log-dir)")
    path = agent_path(cfg["task"], cfg["control"])
    path.parent.mkdir(parents=True, exist_ok=True)
    save_for_inference(source, path, cfg["algo"])
    learned = summarize(results["learned"][seed], results["metrics"])
    scripted = summarize(results["scripted"], results["metrics"])
    info = {"task": cfg["task"], "control": cfg["control"], "algo": cfg["algo"],
            "steps": cfg["steps"], "training_seed": seed, "fidelity": cfg["fidelity"],
            "eval_fidelity": cfg["eval_fidelity"], "env_kwargs": cfg["env_kwargs"],
            "object_set": cfg["object_set"], "max_episode_steps": cfg["max_episode_steps"],
            "hyperparams": cfg["hyperparams"], "similarity": cfg.get("similarity", "histogram"),
            "actions": cfg.get("actions", "env"), "warm_start": cfg.get("warm_start", 0),
            "keep_clone": cfg.get("keep_clone", 0.0),
            "trained_at": measured_at,
            "train_wall_s": results["train_wall"][seed],
            "evaluation": {"seeds": [results["learned"][seed][0]["seed"],
                                     results["learned"][seed][-1]["seed"]],
                           "learned": learned, "scripted": scripted}}
    atomic_write(path.with_suffix(".json"), json.dumps(info, indent=1, default=float) + "\n")
    return path


class LearnedPolicy:
    """A trained SB3 model with the scripted policies' ``predict()`` (see the module).

    The observation gets the features the agent was trained with (``rl.features``: the touch
    similarity of Identify-v1 / Retrieve-v1 candidates). A MaskablePPO agent takes
    ``action_masks`` when the caller passes them (SB3-contrib's ``evaluate_policy`` passes the
    env's ``action_masks()``: the robot's own bookkeeping of probed cells and taps), else the
    mask the observation implies (``observation_mask``).

    An agent trained with candidate-level actions (``actions="candidate"``, Identify-v1) acts
    on the plain env through ``CandidateActionMapper``: its choice becomes a tap at the next
    level, and the relocalization after a touching tap is answered without the model. That
    bookkeeping is per env, so ``predict`` then takes one observation at a time, and a new
    episode is told by ``episode_start`` or by an observation with no taps yet."""

    def __init__(self, model, info: dict):
        from tactofind_envs.registration import task_id
        from tactofind_policies.rl.features import FEATURES, SimilarityFeatures

        self.model = model
        self.info = info
        # An agent trained before a key was added to its task acts on the keys it knows.
        self.known_keys = getattr(getattr(model, "observation_space", None), "spaces", None)
        self.masked = type(model).__name__ == "MaskablePPO"
        # A shipped agent's record keeps the id it was trained on (-v0): its task's current id.
        task = info.get("task")
        uses_features = (info.get("control", "primitive") == "primitive" and task is not None
                         and task_id(task).split("/")[-1] in FEATURES)
        self.features = (SimilarityFeatures(info.get("similarity", "histogram"))
                         if uses_features else None)
        self.mapper = None
        if info.get("actions", "env") == "candidate":
            from tactofind_envs.tasks.identify import identify_layout
            from tactofind_policies.rl.candidate_tapping import CandidateActionMapper

            n = int(model.action_space.n) // 2
            self.mapper = CandidateActionMapper(identify_layout(n), n)

    def reset(self) -> None:
        if self.mapper is not None:
            self.mapper.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True,
                action_masks=None):
        if self.features is not None and KEY not in observation:  # a wrapped env added it
            observation = self.features.add(observation)
        if self.mapper is not None:
            return self._predict_candidate(observation, episode_start, deterministic)
        return self._predict(observation, state, episode_start, deterministic, action_masks)

    def _predict_candidate(self, obs, episode_start, deterministic):
        from tactofind_policies.rl.candidate_tapping import candidate_mask

        batched = np.ndim(obs["candidate_mask"]) > 1
        if batched and len(obs["candidate_mask"]) != 1:
            raise ValueError("an agent with candidate actions acts on one env at a time "
                             f"(got a batch of {len(obs['candidate_mask'])} observations)")
        one = {k: np.asarray(v)[0] for k, v in obs.items()} if batched else obs
        starting = episode_start is not None and bool(np.ravel(episode_start)[0])
        if starting or not np.any(one["candidate_taps"]):
            self.mapper.reset()
        action = self.mapper.follow_up(one)
        if action is None:
            mask = candidate_mask(one)
            choice, _ = self._predict(one, None, None, deterministic, mask)
            action = self.mapper.env_action(one, int(np.ravel(choice)[0]))
        return (np.array([action]) if batched else np.array(action)), None

    def _predict(self, observation, state, episode_start, deterministic, action_masks):
        if self.known_keys is not None:
            observation = {k: v for k, v in observation.items() if k in self.known_keys}
        if not self.masked:
            return self.model.predict(observation, state, episode_start, deterministic)
        if action_masks is None:
            action_masks = observation_mask(observation, int(self.model.action_space.n))
        return self.model.predict(observation, state, episode_start, deterministic,
                                  action_masks=action_masks)


def learned_policy(task_id: str, control: str = "primitive") -> LearnedPolicy:
    """The shipped agent for ``task_id`` in ``control``; a FileNotFoundError names what is
    shipped when there is none."""
    path = agent_path(task_id, control)
    if not path.exists():
        raise FileNotFoundError(
            f"no learned agent shipped for {task_id!r} with control={control!r} (looked for "
            f"{path.name}); shipped: {shipped_agents() or 'none'}")
    from tactofind_policies.rl.harness import algorithm

    info = json.loads(path.with_suffix(".json").read_text())
    return LearnedPolicy(algorithm(info["algo"]).load(path, device="cpu"), info)
