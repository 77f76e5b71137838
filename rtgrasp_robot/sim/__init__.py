"""Simulated workcells: the world the mock driver acts in and the ``sim`` camera sees.

Worlds are registered under ``driver.world.type``. The mock driver moves the hand of a
:class:`HandWorld`: ``mujoco`` (physics: a Franka hand moved along the planned TCP path, physical
finger contacts, the outcome decided by whether the object really lifts) or ``kinematic`` (exact
geometry, no physics: fast and deterministic). The bridge driver can drive the FR3 of the
``physics`` world (:mod:`rtgrasp_robot.sim.physics`): franky-sim's MuJoCo arm behind the real
bridge, pylibfranka and the libfranka protocol. The worlds register in :mod:`rtgrasp_robot.workcell.backends`.
"""

from rtgrasp_robot.sim.world import HandWorld, LiftEvidence, World, WorldConfig

__all__ = ["HandWorld", "LiftEvidence", "World", "WorldConfig"]
