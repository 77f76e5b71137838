"""Exact primitive geometry of a table with one object: ray casting and point containment.

The ``kinematic`` world (:mod:`rtgrasp_robot.sim.kinematic`) is built on it.
"""

from rtgrasp_robot.scene.table_scene import PlacedPart, TableScene

__all__ = ["PlacedPart", "TableScene"]
