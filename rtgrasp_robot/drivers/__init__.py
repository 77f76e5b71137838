"""Drivers: the only code that moves an arm. One :class:`Driver` interface, backends by ``driver.type``."""

from rtgrasp_robot.drivers.driver import Driver, DriverConfig, ExecutionRecord, GripperEvent
from rtgrasp_robot.drivers.bridge import config_bridge as _bridge  # noqa: F401  (registers "bridge")
from rtgrasp_robot.drivers.mock import config_mock as _mock  # noqa: F401  (registers "mock")

__all__ = ["Driver", "DriverConfig", "ExecutionRecord", "GripperEvent"]
