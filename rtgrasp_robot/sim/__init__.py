"""Simulated workcells: the world the mock driver acts in and the ``sim`` camera sees.

Two worlds are registered under ``driver.world.type``: ``mujoco`` (physics: a Franka hand
moved along the planned TCP path, physical finger contacts, the outcome decided by whether the
object really lifts) and ``kinematic`` (exact geometry, no physics: fast and deterministic).
"""

from rtgrasp_robot.sim.world import LiftEvidence, World, WorldConfig
from rtgrasp_robot.sim import kinematic as _kinematic  # noqa: F401,E402  (registers "kinematic")
from rtgrasp_robot.sim import mujoco_world as _mujoco  # noqa: F401,E402  (registers "mujoco")

__all__ = ["LiftEvidence", "World", "WorldConfig"]
