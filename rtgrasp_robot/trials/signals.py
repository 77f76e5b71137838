"""SIGTERM and SIGHUP stop a session as Ctrl-C does.

A service manager stops a session with SIGTERM and a closed terminal sends SIGHUP. While
:class:`StopSignals` is installed and armed, either one raises :class:`StopSignal`, a
``KeyboardInterrupt``, where the program is: the trial loop brakes the arm and records the trial
as aborted exactly as for Ctrl-C, and the process exits with ``128 + signal number`` (143 or
129). Only the first signal raises, so the cleanup it starts is not cut short by a second one.
"""

from __future__ import annotations

import signal
from types import FrameType, TracebackType
from typing import Any

STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class StopSignal(KeyboardInterrupt):
    """A stop signal, delivered as an interrupt.

    Attributes:
        signum: The signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def name(self) -> str:
        """``"SIGTERM"`` or ``"SIGHUP"``."""
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """The shell's code for a process ended by this signal."""
        return 128 + self.signum


def interrupt_name(interrupt: BaseException) -> str:
    """What stopped the run, in words: ``"Ctrl-C"``, ``"SIGTERM"`` or ``"SIGHUP"``."""
    return interrupt.name if isinstance(interrupt, StopSignal) else "Ctrl-C"


class StopSignals:
    """Installs the handlers for the ``with`` block and restores the previous ones after it.

    Attributes:
        received: The first stop signal that arrived, if any.
        armed: Whether a signal raises now; disarmed, it is only noted in :attr:`received`.
    """

    def __init__(self, signums: tuple[int, ...] = STOP_SIGNALS) -> None:
        self.signums = signums
        self.received: StopSignal | None = None
        self.armed = True
        self._previous: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.received is not None:
            return
        self.received = StopSignal(signum)
        if self.armed:
            raise self.received

    def __enter__(self) -> StopSignals:
        for signum in self.signums:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
