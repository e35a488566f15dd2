"""Reference policies: the TactoFind paper's scripted method and its baselines.

``scripted_policy(env, variant)`` returns the policy for the env's task. Policies follow
Stable-Baselines3's ``predict(observation, state=None, episode_start=None, deterministic=True)``
and read observations only; the env is consulted once, for the layout of its action space.
"""

from __future__ import annotations

VARIANTS = ("tactofind", "particle_filter", "no_relocalization", "noisy_contact", "geometric")


def scripted_policy(env, variant: str = "tactofind"):
    """The paper's policy (``"tactofind"``) or a baseline for ``env``'s task (primitive control).

    - ``particle_filter``: Localize-v0 only, Murali et al. (2018)-style probing.
    - ``no_relocalization``: tapping without moving the hand to follow the object.
    - ``noisy_contact``: the paper's policy; make the env with ``sensor_noise`` > 0 for the row.
    - ``geometric``: identification by the non-learned radial-histogram matcher.
    """
    from tactofind_envs.tasks.grasp import GraspEnv
    from tactofind_envs.tasks.identify import IdentifyEnv
    from tactofind_envs.tasks.localize import LocalizeEnv
    from tactofind_envs.tasks.retrieve import RetrieveEnv
    from tactofind_policies.encoder import RadialHistogramMatcher
    from tactofind_policies.grasping import CagingGraspPolicy
    from tactofind_policies.identification import TappingIdentifyPolicy
    from tactofind_policies.localization import GridProbePolicy, ParticleFilterPolicy
    from tactofind_policies.retrieval import RetrievePolicy

    if variant not in VARIANTS:
        raise ValueError(f"variant={variant!r} is not one of {VARIANTS}")
    base = env.unwrapped
    if getattr(base, "control", "primitive") != "primitive":
        raise ValueError("scripted policies drive control='primitive' envs")
    matcher = RadialHistogramMatcher() if variant == "geometric" else None
    relocalize = variant != "no_relocalization"
    if isinstance(base, RetrieveEnv):
        return RetrievePolicy(base.grid.num_cells, base.num_objects, matcher, relocalize)
    if isinstance(base, LocalizeEnv):
        if variant == "particle_filter":
            return ParticleFilterPolicy(base.grid.centres, base.num_objects)
        return GridProbePolicy(base.grid.num_cells)
    if isinstance(base, IdentifyEnv):
        return TappingIdentifyPolicy(base.num_objects, matcher, relocalize)
    if isinstance(base, GraspEnv):
        return CagingGraspPolicy()
    raise ValueError(f"no scripted policy for {type(base).__name__}")


__all__ = ["VARIANTS", "scripted_policy"]
