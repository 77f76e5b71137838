"""The mock workcell's world: a table and the current object, known exactly.

The ``synthetic`` camera renders it and the ``mock`` driver's gripper closes on it, so a
session on the mock workcell needs no hardware and no operator.
"""

from rtgrasp_robot.scene.table_scene import PlacedPart, TableScene

__all__ = ["PlacedPart", "TableScene"]
