"""Config of the ``mock`` driver."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.drivers.driver import DriverConfig
from rtgrasp_robot.sim import HandWorld, WorldConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.drivers.mock.mock_driver import MockDriver


@DriverConfig.register("mock")
@dataclass(frozen=True, kw_only=True)
class MockDriverConfig(DriverConfig):
    """A kinematic arm whose hand acts in a simulated world; no hardware needed."""

    time_scale: float = setting(
        0.0, help="pace of execution: 1 = real time, 0.1 = ten times faster, 0 = as fast as possible", ge=0.0, le=10.0
    )
    max_width_m: float = setting(FRANKA_HAND.max_width_m, help="the gripper's full opening [m]", gt=0.0, le=0.2)
    world: WorldConfig = field(default_factory=WorldConfig.default("mujoco"))

    @property
    def simulated(self) -> bool:
        """The mock arm always acts in its simulated world."""
        return True

    def make(self, context: BuildContext) -> MockDriver:
        """Build the driver, starting at the workcell's home configuration, checking plans against its workspace and table."""
        from rtgrasp_robot.drivers.mock.mock_driver import MockDriver
        from rtgrasp_robot.planning.plan_checker import plan_checker

        world = context.world
        if world is not None and not isinstance(world, HandWorld):  # make_world gave the context its world
            raise TypeError(f"the mock driver moves a HandWorld's hand, not a {type(world).__name__}")
        return MockDriver(
            context.robot,
            world,
            q_start_rad=np.array(context.home_q_rad),
            time_scale=self.time_scale,
            max_width_m=self.max_width_m,
            plan_checker=plan_checker(context.robot, context.envelope),
        )

    def make_world(self, context_without_world: BuildContext) -> HandWorld:
        """The simulated world the mock acts in.

        Raises:
            ValueError: The world has no hand for the mock to move (the ``physics`` world is driven
                through the bridge: ``run --world physics``).
        """
        world = self.world.make(context_without_world)
        if not isinstance(world, HandWorld):
            raise ValueError(  # noqa: TRY004 - a workcell file's choice of world, reported as its ValueError (ConfigError)
                f"the mock driver moves the hand of a mujoco or kinematic world; the {world.name} world moves a "
                "simulated arm through the bridge: use run --world physics"
            )
        return world
