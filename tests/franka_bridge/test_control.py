"""The 1 kHz logic alone: made-up robot states, a fake clock, no sockets, threads or SDK."""

from __future__ import annotations

import numpy as np
import pytest
from franka_bridge.backend import Sample
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.control import CONTROL_PERIOD_S, Heartbeat, Motion, MotionControl
from franka_bridge.protocol import MotionPhase

from tests.conftest import HOME_Q_RAD

LIMITS = LIMITS_BY_MODEL["fr3"]
WATCHDOG_S = 0.25
VELOCITY_RTOL = 1e-6
REST_VELOCITY_RAD_S = 1e-3


class FakeClock:
    """A monotonic clock that moves only when told to [s]."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def ramp(samples: int, step_rad: float = 1e-4) -> np.ndarray:
    """Joint 1 moving at ``step_rad`` per cycle from home (samples, 7) [rad]."""
    q = np.tile(HOME_Q_RAD, (samples, 1))
    q[:, 0] += step_rad * np.arange(samples)
    return q


def sample(k: int, q_rad: np.ndarray) -> Sample:
    return Sample(k * CONTROL_PERIOD_S, q_rad, np.zeros(7), q_rad, tuple(np.eye(4).flatten()), "Move")


def run(control: MotionControl, periods_s: list[float], clock: FakeClock | None = None, on_cycle=None) -> list[tuple[np.ndarray, bool]]:
    """Step through ``periods_s`` (or until finished), as the SDK's loop would."""
    commands = []
    for k, period_s in enumerate(periods_s):
        if clock is not None:
            clock.now_s += period_s
        if on_cycle is not None:
            on_cycle(k)
        q, finished = control.step(sample(k, commands[-1][0] if commands else control.motion.q_rad[0]), period_s)
        commands.append((np.array(q), finished))
        if finished:
            break
    return commands


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock()


def test_each_cycle_commands_the_next_sample_and_the_last_one_finishes(clock):
    q_rad = ramp(50)
    motion = Motion("s", 1, "ramp", q_rad)
    heartbeat = Heartbeat(clock)
    commands = run(
        MotionControl(motion, LIMITS, heartbeat, watchdog_s=WATCHDOG_S), [0.0] + [CONTROL_PERIOD_S] * 100, clock, lambda k: heartbeat.beat()
    )

    np.testing.assert_array_equal([q for q, _ in commands], q_rad)
    assert [finished for _, finished in commands] == [False] * 49 + [True]
    assert motion.cycles == 50 and motion.missed_cycles == 0 and motion.progress == 1.0
    np.testing.assert_array_equal(motion.q_commanded_rad[:50], q_rad)
    np.testing.assert_array_equal(motion.q_measured_rad[1:50], q_rad[:49])  # each row: the state its cycle saw
    assert motion.t_s[49] == pytest.approx(49 * CONTROL_PERIOD_S)


def test_a_late_cycle_skips_the_samples_its_time_covers_and_counts_them_missed(clock):
    q_rad = ramp(20)
    motion = Motion("s", 1, "ramp", q_rad)
    heartbeat = Heartbeat(clock)
    periods = [0.0] + [CONTROL_PERIOD_S] * 4 + [3 * CONTROL_PERIOD_S] + [CONTROL_PERIOD_S] * 20
    commands = run(MotionControl(motion, LIMITS, heartbeat, watchdog_s=WATCHDOG_S), periods, clock, lambda k: heartbeat.beat())

    np.testing.assert_array_equal([q for q, _ in commands], q_rad[[0, 1, 2, 3, 4, *range(7, 20)]])
    assert motion.missed_cycles == 2


@pytest.mark.parametrize("cause", ["watchdog", "stop"])
def test_a_silent_client_or_a_stop_brakes_to_rest_within_the_limits(clock, cause):
    q_rad = ramp(5000, step_rad=LIMITS.dq_max_rad_s[0] * CONTROL_PERIOD_S * 0.5)  # half the velocity limit
    motion = Motion("s", 1, "fast", q_rad)
    heartbeat = Heartbeat(clock)
    control = MotionControl(motion, LIMITS, heartbeat, watchdog_s=WATCHDOG_S)

    def client(k: int) -> None:
        if cause == "stop":
            heartbeat.beat()
            motion.stop_requested = motion.stop_requested or k == 1000
        elif k < 500:
            heartbeat.beat()  # then silence

    commands = run(control, [0.0] + [CONTROL_PERIOD_S] * 20000, clock, client)

    assert control.braking and motion.phase is MotionPhase.BRAKING
    assert motion.reason == ("stop requested" if cause == "stop" else "no request from the client for 250 ms (watchdog)")
    braked_at = 1000 if cause == "stop" else 500 + round(WATCHDOG_S / CONTROL_PERIOD_S)
    commanded = np.array([q for q, _ in commands])
    np.testing.assert_array_equal(commanded[: braked_at - 1], q_rad[: braked_at - 1])  # the trajectory until the brake
    assert len(commands) < len(q_rad) and commands[-1][1], "the brake ended the motion early"
    dq_rad_s = np.diff(commanded, axis=0) / CONTROL_PERIOD_S
    ddq_rad_s2 = np.diff(dq_rad_s, axis=0) / CONTROL_PERIOD_S
    assert np.all(np.abs(dq_rad_s) <= LIMITS.dq_max_rad_s * (1 + VELOCITY_RTOL))
    assert np.all(np.abs(ddq_rad_s2) <= LIMITS.ddq_max_rad_s2 * 1.01)
    assert np.abs(dq_rad_s[-1]).max() < REST_VELOCITY_RAD_S, "at rest in the last cycle"


def test_a_client_that_keeps_talking_is_never_braked(clock):
    motion = Motion("s", 1, "ramp", ramp(2000))
    heartbeat = Heartbeat(clock)
    control = MotionControl(motion, LIMITS, heartbeat, watchdog_s=WATCHDOG_S)
    commands = run(control, [0.0] + [CONTROL_PERIOD_S] * 3000, clock, lambda k: heartbeat.beat() if k % 200 == 0 else None)
    assert not control.braking and len(commands) == 2000 and motion.reason == ""
