"""The arm's kinematic model, built with Pinocchio from example-robot-data's Panda URDF.

The fingers are locked (a parallel gripper is commanded separately), which leaves the seven arm
joints. The TCP is ``panda_hand_tcp``, between the finger pads.

The FR3 shares the Panda's kinematic (DH) parameters in Franka's documentation, so the same
URDF gives its kinematics; what differs, its joint limits, comes from :mod:`.limits`.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import MissingExtraError
from rtgrasp_robot.robot.limits import JointLimits, limits_for

TCP_FRAME = "panda_hand_tcp"
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
ARM_FRAMES_NEAR_TABLE = ("panda_link5", "panda_link6", "panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger", TCP_FRAME)
PANDA_URDF_PARTS = ("cmeel.prefix", "share", "example-robot-data", "robots", "panda_description", "urdf", "panda.urdf")


def find_panda_urdf() -> Path:
    """Locate the Panda URDF that example-robot-data installs under ``cmeel.prefix``.

    Raises:
        MissingExtraError: example-robot-data is not installed.
    """
    for entry in sys.path:
        candidate = Path(entry).joinpath(*PANDA_URDF_PARTS)
        if candidate.is_file():
            return candidate
    raise MissingExtraError("example-robot-data", "core")


def _pinocchio():
    try:
        import pinocchio
    except ImportError:
        raise MissingExtraError("pinocchio (pip package 'pin')", "core") from None
    return pinocchio


class RobotModel:
    """Kinematics and limits of one arm.

    Args:
        name: ``"panda"`` or ``"fr3"``.
        urdf_path: URDF to load; defaults to example-robot-data's Panda.
        limits: Joint limits; default: the model's published limits.
    """

    def __init__(self, name: str = "panda", urdf_path: Path | None = None, limits: JointLimits | None = None) -> None:
        pin = _pinocchio()
        self.name = name
        self.urdf_path = Path(urdf_path) if urdf_path else find_panda_urdf()
        self.limits = limits or limits_for(name)
        full = pin.buildModelFromUrdf(str(self.urdf_path))
        lock = [full.getJointId(j) for j in FINGER_JOINTS]
        q_ref = pin.neutral(full)
        self.model = pin.buildReducedModel(full, lock, q_ref)
        self.model.lowerPositionLimit = self.limits.q_min_rad.copy()
        self.model.upperPositionLimit = self.limits.q_max_rad.copy()
        self.data = self.model.createData()
        self.tcp_frame_id = self.model.getFrameId(TCP_FRAME)
        self.frame_ids = {name: self.model.getFrameId(name) for name in ARM_FRAMES_NEAR_TABLE}
        self.dof = self.model.nq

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


@lru_cache(maxsize=4)
def load_robot(name: str) -> RobotModel:
    """A cached :class:`RobotModel` for a model name."""
    return RobotModel(name)
