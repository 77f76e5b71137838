"""Holding the simulator's fixed steps to a multiple of wall-clock time.

franky-sim's own loop sleeps what is left of each 1 ms step after the step's work, so every
oversleep of the kernel's timer (about 60 us here) and the work done between its steps (the
requests, the evidence) make the simulation fall behind: it ran at about 0.88 of real time. A
:class:`Pacer` keeps an absolute schedule instead, so a late step is made up by the next sleep,
and it can run the schedule faster than real time (``speed`` > 1), which the physics world allows
because every clock that matters to a trial (the robot's, the trajectory's, the settling and the
hold) is the simulation's.
"""

from __future__ import annotations

import time
from collections.abc import Callable

MAX_LAG_S = 0.02
"""How far behind its schedule the loop may fall before the schedule is moved to now [s], so a stall
is not followed by a burst of steps that the bridge must answer at once."""


class Pacer:
    """An absolute schedule of steps of ``step_s`` simulated seconds at ``speed`` times real time.

    Args:
        step_s: Simulated time per step [s].
        speed: Simulated seconds per wall-clock second (1.0: real time).
        clock: A monotonic clock [s] (``time.perf_counter``; tests pass a fake).
        sleep: Sleeps a duration [s] (``time.sleep``).

    Attributes:
        steps: Steps paced so far.
        lags: Times the loop fell more than :data:`MAX_LAG_S` behind and the schedule moved.
    """

    def __init__(
        self,
        step_s: float,
        speed: float = 1.0,
        *,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if step_s <= 0.0 or speed <= 0.0:
            raise ValueError(f"step_s and speed must be positive, got {step_s} and {speed}")
        self.period_s = step_s / speed
        self._clock = clock
        self._sleep = sleep
        self._start_s = clock()
        self._next_s = self._start_s
        self.steps = 0
        self.lags = 0

    def wait(self) -> None:
        """Sleep until the next step is due (after one step's work)."""
        self.steps += 1
        self._next_s += self.period_s
        delay_s = self._next_s - self._clock()
        if delay_s > 0.0:
            self._sleep(delay_s)
        elif delay_s < -MAX_LAG_S:
            self._next_s = self._clock()
            self.lags += 1

    def achieved_speed(self, step_s: float) -> float:
        """Simulated seconds per wall-clock second so far, for steps of ``step_s`` [s]."""
        elapsed_s = self._clock() - self._start_s
        return self.steps * step_s / elapsed_s if elapsed_s > 0.0 else 0.0
