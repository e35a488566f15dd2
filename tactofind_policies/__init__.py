"""Reference policies: the TactoFind paper's scripted method and its baselines.

``scripted_policy(env, variant)`` returns the policy for the env's task. Policies follow
Stable-Baselines3's ``predict(observation, state=None, episode_start=None, deterministic=True)``
and read observations only; the env is consulted once, for the layout of its action space.
"""

from __future__ import annotations

from tactofind_envs.extras import require

require("policies", ("torch", "stable_baselines3", "sb3_contrib", "matplotlib", "tqdm"))

VARIANTS = ("tactofind", "particle_filter", "no_relocalization", "geometric", "high_grasp",
            "k_by_groups", "k_by_spread")


def scripted_policy(env, variant: str = "tactofind"):
    """The paper's policy (``"tactofind"``) or a baseline for ``env``'s task (primitive control;
    Grasp-v1 also joint control).

    - ``particle_filter``: Localize-v1 only, Murali et al. (2018)-style probing.
    - ``no_relocalization``: tapping without moving the hand to follow the object.
    - ``geometric``: identification by the non-learned radial-histogram matcher.
    - ``high_grasp``: Grasp-v1 and Retrieve-v1 with a higher grasp (level 3; in Retrieve 40 %
      of the tapped height) instead of the low cage (tactofind_policies.grasping).
    - ``k_by_groups``: Localize-v1 and Retrieve-v1 with K hidden, answered as the number of
      groups of occupied cells instead of splitting groups by area
      (tactofind_policies.localization).
    - ``k_by_spread``: the same envs, K answered from the map's shape (the k whose K-means
      clusters are compact enough; ``estimate_num_objects(rule="spread")``).

    Grasp-v1 in ``control="joint"`` gets the same caging grasp as setpoint deltas
    (``tactofind_policies.joint_grasp.JointCagingGraspPolicy``).

    The paper's noisy-contact ablation is the env's ``sensor_noise`` keyword under the
    ``tactofind`` policy, not a policy variant.
    """
    from tactofind_envs.tasks.grasp import GraspEnv
    from tactofind_envs.tasks.identify import IdentifyEnv
    from tactofind_envs.tasks.localize import LocalizeEnv
    from tactofind_envs.tasks.retrieve import RetrieveEnv
    from tactofind_policies.encoder import RadialHistogramMatcher
    from tactofind_policies.grasping import DEFAULT_GRASP_LEVEL, HIGH_GRASP_LEVEL, CagingGraspPolicy
    from tactofind_policies.identification import TappingIdentifyPolicy
    from tactofind_policies.localization import GridProbePolicy, ParticleFilterPolicy
    from tactofind_policies.retrieval import RetrievePolicy

    if variant not in VARIANTS:
        raise ValueError(f"variant={variant!r} is not one of {VARIANTS}")
    base = env.unwrapped
    if getattr(base, "control", "primitive") != "primitive":
        if isinstance(base, GraspEnv) and variant in ("tactofind", "high_grasp"):
            from tactofind_policies.joint_grasp import JointCagingGraspPolicy

            return JointCagingGraspPolicy(HIGH_GRASP_LEVEL if variant == "high_grasp"
                                          else DEFAULT_GRASP_LEVEL)
        raise ValueError("scripted policies drive control='primitive' envs (Grasp-v1 also "
                         "control='joint': tactofind_policies.joint_grasp)")
    matcher = RadialHistogramMatcher() if variant == "geometric" else None
    relocalize = variant != "no_relocalization"
    high = variant == "high_grasp"
    layout = base.action_layout
    k_rule = {"k_by_groups": "groups", "k_by_spread": "spread"}.get(variant, "area")
    if isinstance(base, RetrieveEnv):
        return RetrievePolicy(layout, base.taps.num_candidates, matcher, relocalize,
                              grasp_level=None if high else DEFAULT_GRASP_LEVEL,
                              cell_size=base.map.grid.cell_size, k_rule=k_rule)
    if isinstance(base, LocalizeEnv):
        if variant == "particle_filter":
            return ParticleFilterPolicy(layout, base.grid.centers, base.num_objects)
        return GridProbePolicy(layout, base.map.grid.cell_size, k_rule)
    if isinstance(base, IdentifyEnv):
        return TappingIdentifyPolicy(layout, base.num_objects, matcher, relocalize)
    if isinstance(base, GraspEnv):
        return CagingGraspPolicy(layout, HIGH_GRASP_LEVEL if high else DEFAULT_GRASP_LEVEL)
    raise ValueError(f"no scripted policy for {type(base).__name__}")


def learned_policy(task_id: str, control: str = "primitive"):
    """The shipped learned agent for ``task_id`` (see tactofind_policies.learned)."""
    from tactofind_policies.learned import learned_policy as load

    return load(task_id, control)


__all__ = ["VARIANTS", "learned_policy", "scripted_policy"]
