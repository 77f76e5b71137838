"""What every device (camera, driver) shares: connect, disconnect, and use as a context manager."""

from __future__ import annotations

import abc
from typing import Self

from rtgrasp_robot.errors import RtGraspError


class Device(abc.ABC):
    """A connectable device. Use as a context manager, or call :meth:`connect` first.

    Subclasses set :attr:`not_connected_error` to the error raised when a method that needs the
    connection is called before :meth:`connect`.
    """

    not_connected_error: type[RtGraspError] = RtGraspError

    def __init__(self) -> None:
        self._connected = False

    @property
    def is_connected(self) -> bool:
        """Whether :meth:`connect` has been called (and not :meth:`disconnect`)."""
        return self._connected

    def connect(self) -> None:
        """Open the device."""
        self._connected = True

    def disconnect(self) -> None:
        """Close the device."""
        self._connected = False

    def _require_connected(self) -> None:
        if not self._connected:
            raise self.not_connected_error(f"{type(self).__name__} is not connected; call .connect() first")

    def __enter__(self) -> Self:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disconnect()
