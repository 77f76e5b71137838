"""Config of the ``mock`` driver."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.drivers.driver import DriverConfig
from rtgrasp_robot.geometry.transforms import make_transform

if TYPE_CHECKING:
    from rtgrasp_robot.drivers.mock.mock_driver import MockDriver
    from rtgrasp_robot.scene import TableScene
    from rtgrasp_robot.trials.context import BuildContext


@DriverConfig.register("mock")
@dataclass(frozen=True, kw_only=True)
class MockDriverConfig(DriverConfig):
    """A kinematic arm and gripper acting in a known table scene; no hardware needed."""

    time_scale: float = setting(
        0.0, help="pace of execution: 1 = real time, 0.1 = ten times faster, 0 = as fast as possible", ge=0.0, le=10.0
    )
    max_width_m: float = setting(0.08, help="the gripper's full opening [m]", gt=0.0, le=0.2)

    def make(self, context: BuildContext) -> MockDriver:
        """Build the driver, starting at the workcell's home configuration."""
        from rtgrasp_robot.drivers.mock.mock_driver import MockDriver

        return MockDriver(
            context.robot,
            context.scene,
            q_start_rad=np.array(context.workcell.robot.home_q_rad),
            time_scale=self.time_scale,
            max_width_m=self.max_width_m,
        )

    def make_scene(self, context_without_scene: Any) -> TableScene:
        """The mock acts in a table scene at the workcell's table pose."""
        from rtgrasp_robot.scene import TableScene

        origin = context_without_scene.workcell.table.origin_m
        return TableScene(make_transform(np.eye(3), origin))
