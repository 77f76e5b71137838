"""The board in a simulated workcell: on the flange for collection, on the table for the check."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.transforms import make_transform, rot_x

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.board import BoardConfig
    from rtgrasp_robot.sim import World
    from rtgrasp_robot.workcell.hand_eye import HandEyeConfig

BOARD_ABOVE_TABLE_M = 0.0005
"""The table board's printed face sits this far above the table top, so the two do not z-fight [m]."""


def show_mounted_board(world: World, handeye: HandEyeConfig, base_T_tcp: NDArray[np.float64]) -> None:
    """Put the calibration board on the flange, where ``handeye`` mounts it.

    Args:
        world: The simulated workcell.
        handeye: The hand-eye settings (board and ``tcp_T_mounted``).
        base_T_tcp: The arm's TCP pose now [m].
    """
    from rtgrasp_robot.sim.mjcf import BoardPlacement

    world.show_board(BoardPlacement(handeye.board, True, tuple(map(tuple, handeye.tcp_T_mounted()))), base_T_tcp)


def show_table_board(
    world: World, board: BoardConfig, table_origin_m: tuple[float, float, float], base_T_tcp: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Lay the board face up at the table's centre; returns where it lies, ``base_T_board`` [m].

    Args:
        world: The simulated workcell.
        board: The board.
        table_origin_m: The table top's centre in the base frame [m].
        base_T_tcp: The arm's TCP pose now [m].
    """
    from rtgrasp_robot.sim.mjcf import BoardPlacement

    centre = np.array([table_origin_m[0], table_origin_m[1], table_origin_m[2] + BOARD_ABOVE_TABLE_M])
    base_T_board = make_transform(rot_x(np.pi), centre - rot_x(np.pi) @ board.centre_board_m)
    world.show_board(BoardPlacement(board, False, tuple(map(tuple, base_T_board))), base_T_tcp)
    return base_T_board
