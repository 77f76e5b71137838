"""The settings a built workcell hands the stages, read from its configuration."""

from __future__ import annotations

import math

from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.geometry.deprojection import DeprojectionSettings
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.schema import load_workcell


def test_deprojection_takes_the_grasp_and_table_sections() -> None:
    raw = {
        "driver": {"world": {"type": "kinematic"}},
        "grasp": {"depth_window_px": 7, "depth_below_top_m": 0.03, "min_tcp_height_m": 0.015, "centring_max_shift_m": 0.013},
        "table": {"origin_m": [0.5, 0.0, 0.02]},
    }
    cell = build_workcell(load_workcell(raw, "<test>"), "<test>", with_predictor=False)
    settings = cell.deprojection_settings
    assert settings == DeprojectionSettings(
        depth_window_px=7,
        depth_below_top_m=0.03,
        min_tcp_z_m=settings.min_tcp_z_m,
        table_z_m=0.02,
        closing_span_m=FRANKA_HAND.max_width_m,
        centring_max_shift_m=0.013,
    ), "the TCP height is read over the hand's full opening, and the grasp slides as far as the config allows"
    assert math.isclose(settings.min_tcp_z_m, 0.035), "the lowest TCP height is above the table top"
