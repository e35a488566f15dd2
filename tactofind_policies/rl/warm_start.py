"""Warm start: behaviour cloning of the scripted method before reinforcement learning.

A fresh Identify-v0 agent with candidate actions declares at once half the time (half its
actions are declares), so its episodes last about two steps, resets dominate the cost, and
declaring at random (1 in 5) is the best it finds: the run of issue 13 collapsed there. The
usual remedy in robot learning is to start from demonstrations. ``warm_start(model, cfg)``
runs the scripted teacher (``teacher_action``: tap the first unfinished candidate, then declare
the most similar one: the paper's method in candidate actions) on ``episodes`` training scenes,
fits the policy to its choices (cross-entropy under the action masks, declares weighted as much
as all taps together) and the value head to the
episodes' discounted returns, and leaves the rest to PPO, which may then learn to stop earlier.

Demonstration scenes are resets seeded ``WARM_START_SEED_BASE + i``: development seeds, below
the published ones (1,000,000 and up).
"""

from __future__ import annotations

import numpy as np

WARM_START_SEED_BASE = 500_000
EPOCHS = 30
BATCH = 256
LEARNING_RATE = 1e-3  # PPO's 3e-4 over these few hundred steps left the answer at chance


def teacher_action(obs: dict, mask: np.ndarray) -> int:
    """The scripted method in candidate actions (rl.candidate_tapping): the first candidate
    still to tap, else declare the one whose touch is most similar to the target's."""
    from tactofind_policies.rl.features import KEY

    n = len(mask) // 2
    unfinished = np.flatnonzero(mask[:n])
    return int(unfinished[0]) if len(unfinished) else n + int(np.argmax(obs[KEY]))


def demonstrations(env, episodes: int, gamma: float, seed_base: int = WARM_START_SEED_BASE):
    """The teacher's (observations, actions, masks, discounted returns) over ``episodes``."""
    observations, actions, masks, returns = [], [], [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed_base + i)
        rewards, done = [], False
        while not done:
            mask = env.action_masks()
            action = teacher_action(obs, mask)
            observations.append(obs)
            actions.append(action)
            masks.append(mask)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(float(reward))
            done = terminated or truncated
        discounted, total = [], 0.0
        for reward in reversed(rewards):
            total = reward + gamma * total
            discounted.append(total)
        returns.extend(reversed(discounted))
    stacked = {k: np.stack([o[k] for o in observations]) for k in observations[0]}
    return stacked, np.array(actions), np.stack(masks), np.array(returns, np.float32)


def behaviour_clone(model, data, epochs: int = EPOCHS, batch: int = BATCH, seed: int = 0,
                    learning_rate: float = LEARNING_RATE) -> dict:
    """Fit a MaskablePPO model's policy to the demonstrated actions and its value head to
    their returns; returns the final epoch's mean losses and the policy's agreement."""
    import torch

    observations, actions, masks, returns = data
    n_candidates = masks.shape[1] // 2
    declares = actions >= n_candidates
    # One declare per episode against tens of taps: weight the classes equally, or the answer,
    # the decision that scores, is the part the clone gets wrong.
    weights = np.where(declares, (~declares).sum() / max(1, declares.sum()), 1.0).astype(np.float32)
    policy = model.policy
    policy.set_training_mode(True)
    saved_rates = [group["lr"] for group in policy.optimizer.param_groups]
    for group in policy.optimizer.param_groups:
        group["lr"] = learning_rate
    rng = np.random.default_rng(seed)
    n = len(actions)
    for _ in range(epochs):
        policy_losses, value_losses = [], []
        order = rng.permutation(n)
        for start in range(0, n, batch):
            idx = order[start:start + batch]
            obs, _ = policy.obs_to_tensor({k: v[idx] for k, v in observations.items()})
            values, log_prob, _ = policy.evaluate_actions(
                obs, torch.as_tensor(actions[idx]), action_masks=torch.as_tensor(masks[idx]))
            w = torch.as_tensor(weights[idx])
            policy_loss = -(w * log_prob).sum() / w.sum()
            value_loss = torch.nn.functional.mse_loss(values.flatten(),
                                                      torch.as_tensor(returns[idx]))
            loss = policy_loss + 0.5 * value_loss
            policy.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
            policy.optimizer.step()
            policy_losses.append(policy_loss.item())
            value_losses.append(value_loss.item())
    for group, rate in zip(policy.optimizer.param_groups, saved_rates, strict=True):
        group["lr"] = rate
    policy.set_training_mode(False)
    with torch.no_grad():
        obs, _ = policy.obs_to_tensor(observations)
        chosen = policy.get_distribution(obs, action_masks=masks).get_actions(deterministic=True)
    same = chosen.cpu().numpy() == actions
    return {"samples": n, "policy_loss": float(np.mean(policy_losses)),
            "value_loss": float(np.mean(value_losses)), "agreement": float(np.mean(same)),
            "declare_agreement": float(np.mean(same[declares])) if declares.any() else None}


def warm_start(model, cfg, episodes: int) -> dict:
    """Clone the teacher on ``episodes`` scenes of the agent's own training world."""
    from tactofind_policies.rl.harness import env_factory

    env = env_factory(cfg, fidelity=cfg.fidelity)()
    try:
        data = demonstrations(env, episodes, gamma=float(model.gamma))
    finally:
        env.close()
    return behaviour_clone(model, data)
