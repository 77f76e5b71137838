"""The 1 kHz logic of one motion, apart from threads, sockets and the SDK.

:class:`MotionControl` is what the control thread hands the SDK's loop: its :meth:`~MotionControl.step`
is called once per robot state, indexes the trajectory by the robot's elapsed time, records the
measured state, and, when a stop is requested or the client has been silent for longer than the
watchdog allows, replaces the rest of the trajectory with a jerk-limited Ruckig brake to rest.
It does nothing else in the loop, so it can be driven alone with made-up samples and a fake clock.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from franka_bridge.backend import BackendError, Sample
from franka_bridge.checks import Limits
from franka_bridge.messages import MotionStatus
from franka_bridge.protocol import DOF, MotionPhase

CONTROL_PERIOD_S = 0.001
BRAKE_MARGIN_CYCLES = 10_000
"""Record rows kept beyond the trajectory's length, for the brake and missed cycles."""
MISSED_CYCLE_FACTOR = 1.5
"""A period longer than this many control periods counts the cycles it skipped as missed."""


class Heartbeat:
    """When the client last spoke, on a monotonic clock.

    Args:
        clock: The clock [s] (``time.monotonic`` by default; tests pass a fake).
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._last_s = clock()

    def beat(self) -> None:
        """The client spoke now."""
        self._last_s = self._clock()

    def silence_s(self) -> float:
        """How long the client has been silent [s]."""
        return self._clock() - self._last_s


class Motion:
    """One uploaded trajectory and what the arm did with it.

    The control thread writes the record arrays and ``cycles``; other threads read them only
    after ``finished`` is set, apart from ``index``/``phase`` (single attribute reads).

    Args:
        session: The client's session id.
        seq: The motion's sequence number in that session.
        name: What it is, for people.
        q_rad: The checked trajectory (N, 7) [rad], one row per control cycle.
    """

    def __init__(self, session: str, seq: int, name: str, q_rad: NDArray[np.float64]) -> None:
        self.session = session
        self.seq = seq
        self.name = name
        self.q_rad = q_rad
        rows = len(q_rad) + BRAKE_MARGIN_CYCLES
        self.t_s = np.zeros(rows)
        self.q_measured_rad = np.zeros((rows, DOF))
        self.dq_measured_rad_s = np.zeros((rows, DOF))
        self.q_commanded_rad = np.zeros((rows, DOF))
        self.cycles = 0
        self.missed_cycles = 0
        self.index = 0
        self.phase = MotionPhase.IDLE
        self.reason = ""
        self.stop_requested = False
        self.finished = threading.Event()

    @property
    def progress(self) -> float:
        """Fraction of the trajectory commanded so far."""
        return min(1.0, self.index / max(1, len(self.q_rad) - 1))

    def status(self) -> MotionStatus:
        """What the state stream and the replies say about this motion."""
        return MotionStatus(self.session, self.seq, self.name, self.phase, self.progress, self.reason)


def brake_profile(q_rad: NDArray, dq_rad_s: NDArray, ddq_rad_s2: NDArray, limits: Limits):
    """A jerk-limited Ruckig trajectory from the given state to rest, within ``limits``.

    Returns:
        The ``ruckig.Trajectory``; sample with ``at_time(t)``.

    Raises:
        BackendError: Ruckig found no braking trajectory.
    """
    from franka_bridge.profiles import ProfileFailed, to_rest

    try:
        return to_rest(q_rad, dq_rad_s, ddq_rad_s2, limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, CONTROL_PERIOD_S)
    except ProfileFailed as err:
        raise BackendError(f"Ruckig found no braking trajectory: {err.result}") from err


class MotionControl:
    """Runs one :class:`Motion`, one control cycle per :meth:`step`.

    Args:
        motion: The motion to run and record.
        limits: The robot's limits, which the brake keeps.
        heartbeat: When the client last spoke.
        watchdog_s: Longest client silence before braking [s].
    """

    def __init__(self, motion: Motion, limits: Limits, heartbeat: Heartbeat, *, watchdog_s: float) -> None:
        self.motion = motion
        self.limits = limits
        self.heartbeat = heartbeat
        self.watchdog_s = watchdog_s
        start = np.array(motion.q_rad[0])
        self._history = [start.copy(), start.copy(), start.copy()]  # the last three commands
        self._last_row = len(motion.q_rad) - 1
        self._brake: Any = None  # the braking profile (a ruckig trajectory) once a stop began
        self._brake_t_s = 0.0
        self._t_s = 0.0

    @property
    def braking(self) -> bool:
        """Whether a stop or the watchdog replaced the trajectory with the brake."""
        return self._brake is not None

    def step(self, sample: Sample, period_s: float) -> tuple[NDArray[np.float64], bool]:
        """One control cycle, called from inside the SDK's loop.

        Args:
            sample: The robot state of this cycle.
            period_s: Time since the previous cycle's state [s] (0 in the first).

        Returns:
            The joint positions to command (7,) [rad], and whether the motion ends with them.

        Raises:
            BackendError: Ruckig found no brake (the SDK's loop ends the motion).
        """
        motion = self.motion
        if motion.cycles and period_s > MISSED_CYCLE_FACTOR * CONTROL_PERIOD_S:
            motion.missed_cycles += round(period_s / CONTROL_PERIOD_S) - 1
        self._t_s += period_s
        row = min(motion.cycles, len(motion.t_s) - 1)
        motion.t_s[row] = sample.time_s
        motion.q_measured_rad[row] = sample.q_rad
        motion.dq_measured_rad_s[row] = sample.dq_rad_s
        motion.cycles += 1
        if self._brake is None and (motion.stop_requested or self.heartbeat.silence_s() > self.watchdog_s):
            self._start_brake()
        if self._brake is not None:
            self._brake_t_s += period_s
            finished = self._brake_t_s >= self._brake.duration
            commanded = np.asarray(self._brake.at_time(min(self._brake_t_s, self._brake.duration))[0])
        else:
            motion.index = min(self._last_row, round(self._t_s / CONTROL_PERIOD_S))
            finished = motion.index >= self._last_row
            commanded = motion.q_rad[motion.index]
        self._history = [self._history[1], self._history[2], commanded]
        motion.q_commanded_rad[row] = commanded
        return commanded, finished

    def _start_brake(self) -> None:
        motion = self.motion
        if motion.stop_requested:
            motion.reason = "stop requested"
        else:
            motion.reason = f"no request from the client for {self.watchdog_s * 1000:g} ms (watchdog)"
        older, previous, last = self._history
        dq_rad_s = (last - previous) / CONTROL_PERIOD_S
        ddq_rad_s2 = (last - 2 * previous + older) / CONTROL_PERIOD_S**2
        self._brake = brake_profile(last, dq_rad_s, ddq_rad_s2, self.limits)
        self._brake_t_s = 0.0
        motion.phase = MotionPhase.BRAKING
