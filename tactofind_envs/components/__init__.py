"""Task components: the memory a task keeps between macro actions.

Each has ``space()`` (its observation keys as a dict of flat Boxes), ``observation()`` and
``reset()``; tasks compose them over a World. The occupancy map is Localize-v0's memory, the tap
memory Identify-v0's, the grasp check Grasp-v0's; Retrieve-v0 uses all three in sequence.
"""

from tactofind_envs.components.grasp_check import GraspCheck
from tactofind_envs.components.occupancy import OccupancyMap, ProbeGrid
from tactofind_envs.components.tap_memory import TapBuffer, TapMemory, TapProgress

__all__ = ["GraspCheck", "OccupancyMap", "ProbeGrid", "TapBuffer", "TapMemory", "TapProgress"]
