"""PhysicsWorld: the default backend, MuJoCo dynamics with guarded-move controllers.

The hand moves only through its actuators (position servos of finite gain: ServoMotion);
touch comes from MuJoCo's touch sensors through the sensing model; objects are free bodies
that move when pushed, and a grasp holds what stays up for the whole hold (HeldLift).
"""

from __future__ import annotations

from tactofind_envs.world.base import World
from tactofind_envs.world.bin_scene import BinScene
from tactofind_envs.world.controllers import Controller
from tactofind_envs.world.judges import HeldLift
from tactofind_envs.world.servo import ServoMotion
from tactofind_envs.world.settings import WorldSettings


class PhysicsWorld(World):
    """The D'Claw on its mount over the bin, K free objects drawn from ``pool`` per episode:
    a BinScene, ServoMotion and the HeldLift judge."""

    def __init__(self, settings: WorldSettings, pool: tuple):
        super().__init__(BinScene(settings, pool), ServoMotion(), HeldLift())

    @property
    def controller(self) -> Controller:
        """The guarded-move controller of this episode (after ``reset``)."""
        return self.motion.controller
