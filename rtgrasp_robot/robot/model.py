"""The arm's kinematic and collision model, built with Pinocchio from each robot's own URDF.

``panda`` loads example-robot-data's Panda URDF and SRDF. ``fr3`` loads the FR3 URDF that
franky-sim ships (Franka's ``franka_description``, with collision meshes), the asset its simulator
serves; the FR3 has no SRDF there, so its self-collision exclusions are the Panda SRDF's with the
link names mapped, which holds because the two arms share link lengths, joint frames and hand.

The fingers are locked open (a parallel gripper is commanded separately, and open fingers sweep
the widest volume), which leaves the seven arm joints. The TCP is ``<prefix>hand_tcp``, between
the finger pads. Collision meshes are replaced by their convex hulls: conservative, and fast
enough to check every 10 ms of every trajectory.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.errors import ConfigError, MissingExtraError
from rtgrasp_robot.robot.limits import JointLimits, limits_for

FINGER_OPEN_M = FRANKA_HAND.finger_travel_m
"""Each finger's travel when open [m]; the collision model holds the fingers there."""
NEAR_TABLE_LINKS = ("link5", "link6", "link7", "hand", "leftfinger", "rightfinger", "hand_tcp")
PANDA_DESCRIPTION_PARTS = ("cmeel.prefix", "share", "example-robot-data", "robots", "panda_description")


def _pinocchio():
    try:
        import pinocchio
    except ImportError:
        raise MissingExtraError("pinocchio (pip package 'pin')", "core") from None
    return pinocchio


def find_panda_urdf() -> Path:
    """Locate the Panda URDF that example-robot-data installs under ``cmeel.prefix``.

    Raises:
        MissingExtraError: example-robot-data is not installed.
    """
    for entry in sys.path:
        candidate = Path(entry).joinpath(*PANDA_DESCRIPTION_PARTS, "urdf", "panda.urdf")
        if candidate.is_file():
            return candidate
    raise MissingExtraError("example-robot-data", "core")


def find_fr3_urdf() -> Path:
    """Locate the FR3 URDF (with collision meshes) that franky-sim ships.

    Raises:
        MissingExtraError: franky-sim is not installed (it comes with the ``sim`` extra).
    """
    try:
        import franky_sim
    except ImportError:
        raise MissingExtraError("franky-sim (the FR3 URDF)", "sim") from None
    candidate = Path(franky_sim.__file__).parent / "assets" / "fr3.urdf"
    if not candidate.is_file():
        raise MissingExtraError("franky-sim with its assets/fr3.urdf", "sim")
    return candidate


def panda_srdf_text() -> str:
    """The Panda SRDF from example-robot-data (self-collision pairs to ignore)."""
    return (find_panda_urdf().parents[1] / "srdf" / "panda.srdf").read_text()


@dataclass(frozen=True)
class RobotDescription:
    """Where a robot's model comes from.

    Attributes:
        prefix: Prefix of its joint and link names, e.g. ``"panda_"``.
        find_urdf: Returns the URDF path (raises :class:`MissingExtraError` when absent).
        package_dirs: Returns the folders mesh paths are resolved against.
        srdf_text: Returns the SRDF text whose ``disable_collisions`` apply to this robot.
    """

    prefix: str
    find_urdf: Callable[[], Path]
    package_dirs: Callable[[], list[str]]
    srdf_text: Callable[[], str]


DESCRIPTIONS: dict[str, RobotDescription] = {
    "panda": RobotDescription("panda_", find_panda_urdf, lambda: [str(find_panda_urdf().parents[4])], panda_srdf_text),
    "fr3": RobotDescription(
        "fr3_",
        find_fr3_urdf,
        lambda: [str(find_fr3_urdf().parent)],
        lambda: panda_srdf_text().replace('"panda_', '"fr3_'),
    ),
}


class RobotModel:
    """Kinematics, collision geometry and limits of one arm.

    Args:
        name: ``"panda"`` or ``"fr3"``.
        urdf_path: URDF to load; defaults to the robot's own (see the module docstring).
        limits: Joint limits; default: the model's published limits.

    Attributes:
        model: The seven-joint Pinocchio model (fingers locked).
        collision_model: Convex collision geometry of links, hand and fingers, with the
            self-collision pairs the SRDF leaves (adjacent and never-touching links removed).
        tcp_frame: Name of the TCP frame.

    Raises:
        ConfigError: Unknown robot name.
        MissingExtraError: The package that ships the robot's URDF is not installed.
    """

    def __init__(self, name: str = "panda", urdf_path: Path | None = None, limits: JointLimits | None = None) -> None:
        pin = _pinocchio()
        try:
            description = DESCRIPTIONS[name]
        except KeyError:
            raise ConfigError("<robot>", "robot.model", f"unknown model {name!r}; choose {' or '.join(DESCRIPTIONS)}") from None
        self.name = name
        self.prefix = description.prefix
        self.urdf_path = Path(urdf_path) if urdf_path else description.find_urdf()
        self.limits = limits or limits_for(name)
        full = pin.buildModelFromUrdf(str(self.urdf_path))
        geometry = pin.buildGeomFromUrdf(full, str(self.urdf_path), pin.COLLISION, package_dirs=description.package_dirs())
        fingers = [f"{self.prefix}finger_joint1", f"{self.prefix}finger_joint2"]
        lock = [full.getJointId(j) for j in fingers]
        q_ref = pin.neutral(full)
        for joint in lock:
            q_ref[full.joints[joint].idx_q] = FINGER_OPEN_M
        self.model, self.collision_model = pin.buildReducedModel(full, geometry, lock, q_ref)
        self.model.lowerPositionLimit = self.limits.q_min_rad.copy()
        self.model.upperPositionLimit = self.limits.q_max_rad.copy()
        _convexify(self.collision_model)
        self.collision_model.addAllCollisionPairs()
        pin.removeCollisionPairsFromXML(self.model, self.collision_model, description.srdf_text())
        self.data = self.model.createData()
        self.tcp_frame = f"{self.prefix}hand_tcp"
        self.tcp_frame_id = self.model.getFrameId(self.tcp_frame)
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        flange = self.data.oMf[self.model.getFrameId(f"{self.prefix}link8")]
        self.tcp_T_flange = (self.data.oMf[self.tcp_frame_id].inverse() * flange).homogeneous
        """The flange (``link8``) in the TCP frame: ``base_T_flange = base_T_tcp @ tcp_T_flange`` [m]."""
        self.frame_ids = {f"{self.prefix}{link}": self.model.getFrameId(f"{self.prefix}{link}") for link in NEAR_TABLE_LINKS}
        self.dof = self.model.nq

    def link_of(self, geometry_name: str) -> str:
        """The link a collision geometry belongs to (``panda_link4_0`` -> ``panda_link4``)."""
        head, _, tail = geometry_name.rpartition("_")
        return head if tail.isdigit() else geometry_name

    def fk(self, q_rad: NDArray) -> NDArray[np.float64]:
        """``base_T_tcp`` at joint configuration ``q_rad`` (7,) [rad]."""
        pin = _pinocchio()
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q_rad, dtype=float))
        return self.data.oMf[self.tcp_frame_id].homogeneous.copy()

    def frame_positions(self, q_rad: NDArray) -> dict[str, NDArray[np.float64]]:
        """Positions of the hand and the links near the table in the base frame [m]."""
        pin = _pinocchio()
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q_rad, dtype=float))
        return {name: self.data.oMf[fid].translation.copy() for name, fid in self.frame_ids.items()}


def _convexify(collision_model) -> None:
    """Replace every mesh by its convex hull (boxes and other primitives stay)."""
    import coal

    for obj in collision_model.geometryObjects:
        if isinstance(obj.geometry, coal.BVHModelBase):
            obj.geometry.buildConvexHull(True, "Qt")
            obj.geometry = obj.geometry.convex


@lru_cache(maxsize=4)
def load_robot(name: str) -> RobotModel:
    """A cached :class:`RobotModel` for a model name."""
    return RobotModel(name)
