"""The workcell's ``handeye`` section: board, mount and pose set of ``rtgrasp-robot calibrate``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.geometry.board import BoardConfig
from rtgrasp_robot.geometry.transforms import make_transform, rot_x, rot_y, rot_z

Mount = Literal["eye-to-hand", "eye-in-hand"]
"""Where the camera is: fixed beside the robot with the board on the flange, or on the flange with the board still."""
MOUNTS: tuple[Mount, ...] = get_args(Mount)


def rpy_transform(xyz_m: tuple[float, float, float], rpy_deg: tuple[float, float, float]) -> NDArray[np.float64]:
    """A transform from a translation [m] and roll-pitch-yaw [deg] (``R = Rz(yaw) Ry(pitch) Rx(roll)``)."""
    roll, pitch, yaw = (math.radians(a) for a in rpy_deg)
    return make_transform(rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), xyz_m)


@dataclass(frozen=True, kw_only=True)
class HandEyeConfig:
    """How ``rtgrasp-robot calibrate`` calibrates the camera.

    Eye-to-hand, the default board mount is a plate gripped by the fingers, in the plane of the
    approach axis, its centre 9 cm beyond the TCP, its printed face towards the TCP's +y. In the
    simulated workcell that is exactly where the board is; on a real robot it is the rough guess
    the automatic poses are aimed with (a few cm and degrees off is fine).
    """

    mount: Mount = setting(
        "eye-to-hand", help="eye-to-hand: camera fixed, board on the flange; eye-in-hand: camera on the flange, board still"
    )
    board: BoardConfig = field(default_factory=BoardConfig)
    mounted_xyz_m: tuple[float, float, float] = setting(
        (0.0, 0.0, 0.09), help="rough position, in the TCP frame, of the board centre (eye-to-hand) or the camera (eye-in-hand) [m]"
    )
    mounted_rpy_deg: tuple[float, float, float] = setting(
        (-90.0, 0.0, 0.0),
        help="rough orientation of the board frame (eye-to-hand) or the camera's optical frame (eye-in-hand) in the TCP frame, roll-pitch-yaw [deg]",
    )
    board_xyz_m: tuple[float, float, float] = setting(
        (0.5, 0.0, 0.0), help="eye-in-hand: rough position of the still board's centre in the base frame [m]"
    )
    board_rpy_deg: tuple[float, float, float] = setting(
        (180.0, 0.0, 0.0), help="eye-in-hand: rough orientation of the still board (default: flat on the table, face up) [deg]"
    )
    poses: int = setting(20, help="poses of the automatic set", ge=15, le=200)
    distance_m: tuple[float, float] = setting((0.45, 0.75), help="camera-to-board distances of the automatic poses [m]", gt=0.1, le=3.0)
    tilt_deg: tuple[float, float] = setting((15.0, 35.0), help="board tilts away from facing the camera [deg]", ge=0.0, le=60.0)
    settle_s: float = setting(0.5, help="pause after each motion before the capture [s]", ge=0.0, le=10.0)
    check_height_m: float = setting(0.03, help="`calibrate check`: TCP height above the board corners [m]", ge=0.01, le=0.3)
    check_limit_mm: float = setting(5.0, help="`calibrate check`: the largest accepted error [mm]", gt=0.0, le=100.0)

    def tcp_T_mounted(self) -> NDArray[np.float64]:
        """Rough ``tcp_T_board`` (eye-to-hand) or ``tcp_T_camera`` (eye-in-hand) [m]."""
        centre_T = rpy_transform(self.mounted_xyz_m, self.mounted_rpy_deg)
        if self.mount == "eye-to-hand":
            return centre_T @ make_transform(np.eye(3), -self.board.centre_board_m)
        return centre_T

    def base_T_board_still(self) -> NDArray[np.float64]:
        """Eye-in-hand: rough ``base_T_board`` of the still board [m]."""
        return rpy_transform(self.board_xyz_m, self.board_rpy_deg) @ make_transform(np.eye(3), -self.board.centre_board_m)
