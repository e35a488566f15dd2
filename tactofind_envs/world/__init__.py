"""The World: model, data, hand, controllers and sensing behind one small interface.

``make_world(fidelity, settings, pool)`` builds the backend a task asked for: ``"physics"``
(PhysicsWorld, MuJoCo dynamics, the default) or ``"kinematic"`` (KinematicWorld, the declared
approximation for fast training: same scenes and macro actions, no dynamics).
"""

from __future__ import annotations

FIDELITIES = ("physics", "kinematic")


def make_world(fidelity: str, settings, pool):
    """The World backend named by ``fidelity`` for these settings and object pool."""
    if fidelity == "physics":
        from tactofind_envs.world.physics import PhysicsWorld

        return PhysicsWorld(settings, pool)
    if fidelity == "kinematic":
        from tactofind_envs.world.kinematic import KinematicWorld

        return KinematicWorld(settings, pool)
    raise ValueError(f"fidelity={fidelity!r} is not one of {FIDELITIES}")
