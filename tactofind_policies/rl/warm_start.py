"""Warm start: behaviour cloning of the scripted method before reinforcement learning.

Agents trained from scratch settle early on these tasks (a fresh Identify-v1 agent declares at
random; Retrieve-v1 learns to grasp without tapping), so a run may start from demonstrations.
``teacher_data(cfg, episodes)`` runs the run's scripted teacher (``teacher_for``) on scenes
seeded ``WARM_START_SEED_BASE + i`` (development seeds, below the published ones);
``minari_demonstrations(dataset, gamma)`` reads the same from a Minari dataset (``tactofind
record``); ``behaviour_clone(model, data)`` fits the policy to its choices (cross-entropy under the action
masks with the deciding actions weighted as much as all the others, or for continuous actions
the squared error of the mean action, leaving the spread to PPO) and the value head to the
discounted returns. ``KeepClone`` keeps the cloning term during RL, as DAPG does (Rajeswaran et
al., 2018), at a weight that halves every ``half_life`` env steps. The runs that led here are
in CHANGELOG.md (``tactofind bench rl --warm-start``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

WARM_START_SEED_BASE = 500_000
EPOCHS = 30
BATCH = 256
LEARNING_RATE = 1e-3  # PPO's 3e-4 over these few hundred steps left the answer at chance
CLONE_BATCHES = 8  # cloning minibatches after each PPO update (PPO itself takes 5 x 8)
CLONE_HALF_LIFE = 200_000  # env steps over which the kept cloning weight halves
AGREE_TOLERANCE = 0.1  # continuous actions: largest component difference that still agrees


def teacher_action(obs: dict, mask: np.ndarray) -> int:
    """The scripted method in candidate actions (rl.candidate_tapping): the first candidate
    still to tap, else declare the one whose touch is most similar to the target's."""
    from tactofind_policies.rl.features import KEY

    n = len(mask) // 2
    unfinished = np.flatnonzero(mask[:n])
    return int(unfinished[0]) if len(unfinished) else n + int(np.argmax(obs[KEY]))


class Demonstrations(NamedTuple):
    """The teacher's samples: observations (dict of stacked arrays), actions, action masks
    (None for continuous actions), discounted returns and ``decisive`` (bool per sample: does
    this action decide the episode's outcome, as a declare does?)."""

    observations: dict
    actions: np.ndarray
    masks: np.ndarray | None
    returns: np.ndarray
    decisive: np.ndarray


class CandidateTeacher:
    """``teacher_action`` as a teacher; its decisive actions are the declares."""

    def __call__(self, obs: dict, mask: np.ndarray) -> int:
        return teacher_action(obs, mask)

    def decides(self, action: int, mask: np.ndarray) -> bool:
        return int(action) >= len(mask) // 2


class ScriptedTeacher:
    """A stateful scripted policy (``predict()``) as a teacher in the env's own actions,
    restarted every episode; ``decisions`` name the decisive actions of ``layout``."""

    def __init__(self, policy, layout, decisions: tuple[str, ...] = ()):
        self.policy, self.layout, self.decisions = policy, layout, tuple(decisions)

    def reset(self) -> None:
        self.policy.reset()

    def __call__(self, obs: dict, mask) -> int:
        action, _ = self.policy.predict(obs)
        return int(action)

    def decides(self, action: int, mask) -> bool:
        return self.layout.decode(int(action))[0] in self.decisions


class JointGraspTeacher:
    """The joint-control caging grasp (continuous setpoint deltas): no action decides alone."""

    def __init__(self):
        from tactofind_policies.joint_grasp import JointCagingGraspPolicy

        self.policy = JointCagingGraspPolicy()

    def __call__(self, obs: dict, mask) -> np.ndarray:
        return self.policy.act(obs, None)

    def decides(self, action, mask) -> bool:
        return False


RETRIEVE_DECISIONS = ("cluster", "grasp")  # Retrieve-v1's actions weighted like declares


def teacher_for(cfg, env):
    """The run's teacher for ``env`` (the run's training env), called ``(obs, mask or None) ->
    action``, with ``decides(action, mask)`` and optionally ``reset()``: the one
    ``rl.teachers.teacher_of(cfg)`` names (candidate tapping when the run has none)."""
    from tactofind_policies.rl.teachers import teacher_of

    name = getattr(teacher_of(cfg), "name", "candidate")
    if name == "joint_grasp":
        return JointGraspTeacher()
    if name == "pipeline":
        from tactofind_policies import scripted_policy

        return ScriptedTeacher(scripted_policy(env), env.unwrapped.action_layout,
                               RETRIEVE_DECISIONS)
    return CandidateTeacher()


def demonstrations(env, episodes: int, gamma: float, seed_base: int = WARM_START_SEED_BASE,
                   teacher=None) -> Demonstrations:
    """The teacher's ``Demonstrations`` over ``episodes`` (default teacher: candidate
    tapping); masks where the env has them (``action_masks()``)."""
    teacher = CandidateTeacher() if teacher is None else teacher
    masked = hasattr(env, "action_masks")
    observations, actions, masks, returns, decisive = [], [], [], [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed_base + i)
        if hasattr(teacher, "reset"):
            teacher.reset()
        rewards, done = [], False
        while not done:
            mask = env.action_masks() if masked else None
            action = teacher(obs, mask)
            observations.append(obs)
            actions.append(action)
            masks.append(mask)
            decisive.append(teacher.decides(action, mask))
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(float(reward))
            done = terminated or truncated
        returns.extend(_discounted(rewards, gamma))
    stacked = {k: np.stack([o[k] for o in observations]) for k in observations[0]}
    return Demonstrations(stacked, np.array(actions), np.stack(masks) if masked else None,
                          np.array(returns, np.float32), np.array(decisive, bool))


def _discounted(rewards, gamma: float) -> list[float]:
    """Each step's discounted return to the episode's end."""
    out, total = [], 0.0
    for reward in reversed(rewards):
        total = float(reward) + gamma * total
        out.append(total)
    return out[::-1]


def minari_demonstrations(dataset, gamma: float, decides=None) -> Demonstrations:
    """``Demonstrations`` from a Minari dataset (``tactofind record``, or any with the same
    spaces): its observations and actions, the masks its ``infos["action_masks"]`` hold
    (all valid where it has none; None for continuous actions) and discounted returns;
    ``decides(action) -> bool`` marks the decisive samples (default none)."""
    observations, actions, masks, returns = [], [], [], []
    for episode in dataset.iterate_episodes():
        n = len(episode.actions)
        observations.append({k: np.asarray(v)[:n] for k, v in episode.observations.items()})
        actions.append(np.asarray(episode.actions))
        infos = episode.infos or {}
        if "action_masks" in infos:
            masks.append(np.asarray(infos["action_masks"], bool)[:n])
        elif hasattr(dataset.action_space, "n"):
            masks.append(np.ones((n, int(dataset.action_space.n)), bool))
        returns.extend(_discounted(episode.rewards, gamma))
    actions = np.concatenate(actions)
    decisive = np.array([bool(decides(a)) for a in actions] if decides else [False] * len(actions))
    stacked = {k: np.concatenate([o[k] for o in observations]) for k in observations[0]}
    return Demonstrations(stacked, actions, np.concatenate(masks) if masks else None,
                          np.array(returns, np.float32), decisive)


def sample_weights(decisive: np.ndarray) -> np.ndarray:
    """Per-sample cloning weights: one decision per episode against tens of taps or probes,
    so the decisive samples weigh as much as all others together, or the decision that
    scores is the part a clone gets wrong. Without decisive samples all weigh alike."""
    decisive = np.asarray(decisive, bool)
    heavy = (~decisive).sum() / max(1, decisive.sum())
    return np.where(decisive, heavy, 1.0).astype(np.float32)


def clone_step(policy, data, weights, idx, value_weight: float = 0.5) -> float:
    """One gradient step of the weighted cross-entropy to the teacher on samples ``idx``
    (continuous actions: the mean action's squared error), plus ``value_weight`` x the value
    head's squared error to the returns; returns the policy loss."""
    import torch

    observations, actions, masks, returns, _ = data
    obs, _ = policy.obs_to_tensor({k: v[idx] for k, v in observations.items()})
    chosen = torch.as_tensor(actions[idx])
    w = torch.as_tensor(weights[idx])
    if masks is None:  # the mean action to the teacher's; the exploration noise stays PPO's
        distribution = policy.get_distribution(obs)
        values = policy.predict_values(obs)
        error = ((distribution.distribution.mean - chosen) ** 2).sum(dim=1)
        policy_loss = (w * error).sum() / w.sum()
    else:
        values, log_prob, _ = policy.evaluate_actions(
            obs, chosen, action_masks=torch.as_tensor(masks[idx]))
        policy_loss = -(w * log_prob).sum() / w.sum()
    loss = policy_loss
    if value_weight:
        loss = loss + value_weight * torch.nn.functional.mse_loss(
            values.flatten(), torch.as_tensor(returns[idx]))
    policy.optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
    policy.optimizer.step()
    return float(policy_loss.item())


def agreement(policy, data) -> np.ndarray:
    """Per sample: does the policy's deterministic choice equal the teacher's (continuous
    actions: every component within AGREE_TOLERANCE)?"""
    import torch

    observations, actions, masks, _, _ = data
    policy.set_training_mode(False)
    with torch.no_grad():
        obs, _ = policy.obs_to_tensor(observations)
        if masks is None:
            chosen = policy.get_distribution(obs).get_actions(deterministic=True).cpu().numpy()
            space = policy.action_space  # the env clips: a mean past the bound acts at it
            chosen = np.clip(chosen, space.low, space.high)
            return np.abs(chosen - actions).max(axis=1) <= AGREE_TOLERANCE
        chosen = policy.get_distribution(obs, action_masks=masks).get_actions(deterministic=True)
    return chosen.cpu().numpy() == actions


class _LearningRate:
    """Within the block, the policy optimizer steps at ``rate``; PPO's rate is restored after."""

    def __init__(self, policy, rate: float):
        self.groups, self.rate = policy.optimizer.param_groups, rate

    def __enter__(self):
        self.saved = [group["lr"] for group in self.groups]
        for group in self.groups:
            group["lr"] = self.rate

    def __exit__(self, *exc):
        for group, rate in zip(self.groups, self.saved, strict=True):
            group["lr"] = rate


def behaviour_clone(model, data, epochs: int = EPOCHS, batch: int = BATCH, seed: int = 0,
                    learning_rate: float = LEARNING_RATE) -> dict:
    """Fit a (Maskable)PPO model's policy to the demonstrated actions and its value head to
    their returns; returns the final epoch's mean policy loss and the policy's agreement
    (and on the decisive samples alone, where there are some)."""
    actions, decisive = data.actions, data.decisive
    weights = sample_weights(decisive)
    policy = model.policy
    policy.set_training_mode(True)
    rng = np.random.default_rng(seed)
    n = len(actions)
    with _LearningRate(policy, learning_rate):
        for _ in range(epochs):
            order = rng.permutation(n)
            losses = [clone_step(policy, data, weights, order[start:start + batch])
                      for start in range(0, n, batch)]
    same = agreement(policy, data)
    out = {"samples": n, "policy_loss": float(np.mean(losses)), "agreement": float(np.mean(same))}
    if decisive.any():
        out["decision_agreement"] = float(np.mean(same[decisive]))
    return out


def clone_weight(weight: float, steps: int, half_life: int = CLONE_HALF_LIFE) -> float:
    """The kept cloning weight after ``steps`` env steps of RL."""
    return weight * 0.5 ** (steps / half_life)


def keep_clone_callback(data, weight: float, half_life: int = CLONE_HALF_LIFE,
                        batches: int = CLONE_BATCHES, batch: int = BATCH, seed: int = 0):
    """An SB3 callback taking ``batches`` cloning steps (policy only) before each rollout,
    i.e. after each PPO update, at ``clone_weight(weight, steps)`` x PPO's learning rate.
    The step count is the model's, so a resumed run continues the decay."""
    from stable_baselines3.common.callbacks import BaseCallback

    actions = data.actions
    weights = sample_weights(data.decisive)
    rng = np.random.default_rng(seed)

    class KeepClone(BaseCallback):
        def _on_rollout_start(self) -> None:
            policy = self.model.policy
            w = clone_weight(weight, int(self.model.num_timesteps), half_life)
            rate = w * float(policy.optimizer.param_groups[0]["lr"])
            policy.set_training_mode(True)
            with _LearningRate(policy, rate):
                losses = [clone_step(policy, data, weights,
                                     rng.choice(len(actions), min(batch, len(actions)), replace=False),
                                     value_weight=0.0) for _ in range(batches)]
            policy.set_training_mode(False)
            self.logger.record("train/clone_weight", w)
            self.logger.record("train/clone_loss", float(np.mean(losses)))

        def _on_step(self) -> bool:
            return True

    return KeepClone()


def teacher_data(cfg, episodes: int, gamma: float):
    """The teacher's ``demonstrations`` on ``episodes`` scenes of the run's training world."""
    from tactofind_policies.rl.harness import env_factory

    env = env_factory(cfg, fidelity=cfg.fidelity)()
    try:
        return demonstrations(env, episodes, gamma=gamma, teacher=teacher_for(cfg, env))
    finally:
        env.close()
