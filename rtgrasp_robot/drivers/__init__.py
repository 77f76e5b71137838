"""Drivers: the only code that moves an arm. One :class:`Driver` interface, backends by ``driver.type``
(registered in :mod:`rtgrasp_robot.workcell.backends`)."""

from rtgrasp_robot.drivers.driver import Driver, DriverConfig, ExecutionRecord, GripperEvent

__all__ = ["Driver", "DriverConfig", "ExecutionRecord", "GripperEvent"]
