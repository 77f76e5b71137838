"""The objects of a session: their specs (``household.yaml``) and the exact geometry of one on the table.

:mod:`.object_set` reads an object set and the trials it makes; :mod:`.table_raycast` casts rays
into a table with one object, which the ``kinematic`` world (:mod:`rtgrasp_robot.sim.kinematic`)
is built on.
"""

from rtgrasp_robot.objects.table_raycast import PlacedPart, TableScene

__all__ = ["PlacedPart", "TableScene"]
