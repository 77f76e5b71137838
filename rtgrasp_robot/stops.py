"""Ctrl-C, SIGTERM and SIGHUP as a stop request that cannot be lost.

While :class:`StopSignals` is installed, the handler of each stop signal only records the
request; it raises nothing where the program happens to be (Python discards an exception raised
inside a ``__del__`` or a weakref callback, and the program would run on). The request is turned
into a :class:`StopSignal`, a ``KeyboardInterrupt``, at the program's own checkpoints: every step
boundary of a session calls :func:`checkpoint` (model loading between its steps), long waits
use :func:`pause`, and a blocking read of the terminal runs in :func:`interruptible`, the one
place where the handler raises (inside a C call, where nothing can swallow it).

The first request is raised once, at the first checkpoint after it; later checkpoints are quiet,
so the cleanup it starts (braking the arm, journaling the trial) is not cut short, and later
signals are ignored. The process exits with ``128 + signal number`` (130, 143 or 129).

Without an installed :class:`StopSignals`, the functions here wait and return as plain calls do.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType, TracebackType
from typing import Any, Self

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
POLL_S = 0.05
"""How often a wait looks at the stop request [s]."""


class StopSignal(KeyboardInterrupt):
    """A stop request, delivered as an interrupt.

    Attributes:
        signum: The signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def name(self) -> str:
        """``"SIGINT"``, ``"SIGTERM"`` or ``"SIGHUP"``."""
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """The shell's code for a process ended by this signal."""
        return 128 + self.signum


def interrupt_name(interrupt: BaseException | None) -> str:
    """What stopped the run, in words: ``"Ctrl-C"``, ``"SIGTERM"`` or ``"SIGHUP"`` (Ctrl-C when not known)."""
    if isinstance(interrupt, StopSignal) and interrupt.signum != signal.SIGINT:
        return interrupt.name
    return "Ctrl-C"


class StopSignals:
    """Records stop signals for the ``with`` block and restores the previous handlers after it.

    Attributes:
        received: The first stop signal that arrived, if any.
        armed: Whether a checkpoint raises :attr:`received`; it disarms once it has raised it.
    """

    def __init__(self, signums: tuple[int, ...] = STOP_SIGNALS) -> None:
        self.signums = signums
        self.received: StopSignal | None = None
        self.armed = True
        self._raising = 0
        self._previous: dict[int, Any] = {}
        self._outer: StopSignals | None = None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.received is None:
            self.received = StopSignal(signum)
        if self._raising and self.armed:
            raise self.received  # counted as delivered only once it leaves the block (see interruptible)

    def check(self) -> None:
        """Raise the recorded stop request, once.

        Raises:
            StopSignal: A stop signal arrived and no checkpoint has raised it yet.
        """
        if self.armed and self.received is not None:
            self.armed = False
            raise self.received

    def restore(self) -> None:
        """Give the signals back to the handlers that were there before (where a stop must raise
        wherever it lands, as in a verb without checkpoints); a recorded request is raised first.

        Raises:
            StopSignal: A stop signal arrived while this was installed.
        """
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
        self.check()

    def __enter__(self) -> Self:
        global _active
        if threading.current_thread() is threading.main_thread():  # only the main thread may set handlers
            for signum in self.signums:
                if signal.getsignal(signum) is signal.SIG_IGN:
                    continue  # ignored by who started us (nohup, a background job): it stays ignored
                self._previous[signum] = signal.signal(signum, self._handle)
        self._outer, _active = _active, self
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        global _active
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
        _active, self._outer = self._outer, None


_active: StopSignals | None = None


def active() -> StopSignals | None:
    """The installed :class:`StopSignals`, innermost first; ``None`` outside one."""
    return _active


def checkpoint() -> None:
    """Raise a stop request that arrived since the last checkpoint.

    Raises:
        StopSignal: A stop signal arrived.
    """
    if _active is not None:
        _active.check()


def pause(duration_s: float) -> None:
    """Sleep ``duration_s`` [s], ending early with the stop request.

    Raises:
        StopSignal: A stop signal arrived before or during the pause.
    """
    deadline = time.monotonic() + duration_s
    checkpoint()
    while (left := deadline - time.monotonic()) > 0:
        time.sleep(min(left, POLL_S))
        checkpoint()


@contextmanager
def interruptible() -> Iterator[None]:
    """A block that is one blocking C call (``input()``), where the handler may raise at once.

    Raises:
        StopSignal: A stop signal arrived before or during the block.
    """
    stops = _active
    if stops is None:
        yield
        return
    stops.check()
    stops._raising += 1
    try:
        yield
    except StopSignal as stop:
        if stop is stops.received:
            stops.armed = False  # delivered: it leaves the block
        raise
    finally:
        stops._raising -= 1
    stops.check()  # a raise that something inside swallowed is raised here
