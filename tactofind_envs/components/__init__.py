"""Task components: the memory a task keeps between macro actions.

Each has ``space()`` (its observation keys as a dict of flat Boxes), ``observation()`` and
``reset()``; tasks compose them over a World. The occupancy map is Localize-v1's memory, the tap
memory Identify-v1's, the grasp check Grasp-v1's; Retrieve-v1 uses all three in sequence.
"""

from tactofind_envs.components.grasp_check import GraspCheck
from tactofind_envs.components.occupancy import OccupancyMap, ProbeGrid
from tactofind_envs.components.tap_memory import TapBuffer, TapMemory, TapProgress

__all__ = ["GraspCheck", "OccupancyMap", "ProbeGrid", "TapBuffer", "TapMemory", "TapProgress"]
