"""Collision checking with Pinocchio's coal support: links, hand and fingers against the table
and against each other.

The robot's geometry is :attr:`RobotModel.collision_model` (convex hulls of the URDF's collision
meshes, the finger boxes, the SRDF's self-collision pairs). :class:`CollisionChecker` adds the
table as a box whose top is the table surface and pairs it with every robot body but the base
link, which is bolted to it. The grasped object is not in the model: the fingers must reach it,
and the simulated world judges that contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import CollisionError
from rtgrasp_robot.planning.trajectory import JointTrajectory
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

COLLISION_CHECK_PERIOD_S = 0.01
"""Longest time between two checked samples of a trajectory [s]."""
TABLE = "table"


@dataclass(frozen=True, kw_only=True)
class TableBox:
    """The table as a box in the base frame.

    Attributes:
        top_z_m: Height of the table top [m].
        center_xy_m: Centre of the top [m].
        size_xy_m: Edge lengths of the top [m].
        thickness_m: How far the box reaches below the top [m].
    """

    top_z_m: float
    center_xy_m: tuple[float, float]
    size_xy_m: tuple[float, float]
    thickness_m: float = 0.05


@dataclass(frozen=True)
class Contact:
    """Two bodies that touch (link names, or ``"table"``)."""

    first: str
    second: str


class CollisionChecker:
    """Answers whether a configuration or a trajectory collides.

    Args:
        robot: The arm and its collision geometry.
        table: The table, or ``None`` for self-collision only.
        table_margin_m: How close a robot body may come to the table before it counts as a
            contact [m].

    Raises:
        ValueError: A negative margin.
    """

    def __init__(self, robot: RobotModel, table: TableBox | None = None, *, table_margin_m: float = 0.0) -> None:
        pin = _pinocchio()
        import coal

        if table_margin_m < 0:
            raise ValueError(f"table_margin_m must be >= 0, got {table_margin_m}")
        self.robot = robot
        self.table = table
        self.table_margin_m = table_margin_m
        source = robot.collision_model
        geometry = pin.GeometryModel()
        for obj in source.geometryObjects:
            geometry.addGeometryObject(obj)
        for pair in source.collisionPairs:
            geometry.addCollisionPair(pin.CollisionPair(pair.first, pair.second))
        table_pairs: list[int] = []
        if table is not None:
            box = coal.Box(table.size_xy_m[0], table.size_xy_m[1], table.thickness_m)
            centre = np.array([table.center_xy_m[0], table.center_xy_m[1], table.top_z_m - table.thickness_m / 2])
            table_id = geometry.addGeometryObject(pin.GeometryObject(TABLE, 0, pin.SE3(np.eye(3), centre), box))
            base_link = f"{robot.prefix}link0"
            for index, obj in enumerate(source.geometryObjects):
                if robot.link_of(obj.name) != base_link:
                    geometry.addCollisionPair(pin.CollisionPair(index, table_id))
                    table_pairs.append(len(geometry.collisionPairs) - 1)
        self.geometry = geometry
        self.geometry_data = geometry.createData()
        for index in table_pairs:
            self.geometry_data.collisionRequests[index].security_margin = table_margin_m
        self._data = robot.model.createData()
        self._names = [obj.name if obj.name == TABLE else robot.link_of(obj.name) for obj in geometry.geometryObjects]

    @property
    def pair_count(self) -> int:
        """How many pairs of bodies are checked."""
        return len(self.geometry.collisionPairs)

    def contact(self, q_rad: NDArray) -> Contact | None:
        """The first touching pair at ``q_rad`` (7,) [rad], or ``None`` when all are apart."""
        pin = _pinocchio()
        q = np.asarray(q_rad, dtype=float)
        if not pin.computeCollisions(self.robot.model, self._data, self.geometry, self.geometry_data, q, True):
            return None
        for pair, result in zip(self.geometry.collisionPairs, self.geometry_data.collisionResults):
            if result.isCollision():
                first, second = self._names[pair.first], self._names[pair.second]
                return Contact(second, first) if first == TABLE else Contact(first, second)
        return None  # pragma: no cover - computeCollisions reported a contact that no pair holds

    def check_trajectory(self, trajectory: JointTrajectory, period_s: float = COLLISION_CHECK_PERIOD_S) -> None:
        """Refuse a trajectory with a contact at any sample ``period_s`` apart (and the last).

        Raises:
            CollisionError: The first contact in time, naming the pair and the time.
        """
        pin = _pinocchio()
        model, data, geometry, geometry_data = self.robot.model, self._data, self.geometry, self.geometry_data
        for k in sample_indices(len(trajectory.q_rad), trajectory.dt_s, period_s):
            if not pin.computeCollisions(model, data, geometry, geometry_data, trajectory.q_rad[k], True):
                continue
            found = self.contact(trajectory.q_rad[k])
            if found is not None:
                raise CollisionError(found.first, found.second, k * trajectory.dt_s, trajectory.name)


def sample_indices(count: int, dt_s: float, period_s: float) -> list[int]:
    """Indices of samples ``period_s`` apart, always including the first and the last."""
    stride = max(1, int(np.floor(period_s / dt_s + 1e-9)))
    indices = list(range(0, count, stride))
    if indices[-1] != count - 1:
        indices.append(count - 1)
    return indices
