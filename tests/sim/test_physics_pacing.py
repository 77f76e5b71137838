"""The simulator's schedule (:class:`Pacer`), on a fake clock."""

import pytest

from rtgrasp_robot.sim.physics.pacing import MAX_LAG_S, Pacer

STEP_S = 0.001


class FakeTime:
    """A clock that moves only by the work and the sleeps a test asks for."""

    def __init__(self, oversleep_s: float = 0.0) -> None:
        self.now_s = 100.0
        self.oversleep_s = oversleep_s

    def clock(self) -> float:
        return self.now_s

    def sleep(self, duration_s: float) -> None:
        self.now_s += duration_s + self.oversleep_s


def _run(pacer: Pacer, fake: FakeTime, steps: int, work_s: float) -> float:
    start_s = fake.now_s
    for _ in range(steps):
        fake.now_s += work_s
        pacer.wait()
    return fake.now_s - start_s


def test_a_kernel_that_oversleeps_does_not_slow_the_simulation() -> None:
    # franky-sim's own loop sleeps the rest of each step: 60 us late per step runs at 0.88 of real time.
    fake = FakeTime(oversleep_s=60e-6)
    pacer = Pacer(STEP_S, clock=fake.clock, sleep=fake.sleep)
    elapsed_s = _run(pacer, fake, 10_000, work_s=0.3e-3)
    assert elapsed_s == pytest.approx(10.0, abs=2 * fake.oversleep_s)
    assert pacer.lags == 0
    assert pacer.achieved_speed(STEP_S) == pytest.approx(1.0, rel=1e-4)


@pytest.mark.parametrize("speed", [0.5, 2.0, 3.0])
def test_a_speed_runs_that_many_simulated_seconds_per_second(speed: float) -> None:
    fake = FakeTime()
    pacer = Pacer(STEP_S, speed, clock=fake.clock, sleep=fake.sleep)
    assert _run(pacer, fake, 3000, work_s=0.2e-3) == pytest.approx(3.0 / speed)


def test_work_slower_than_the_schedule_runs_flat_out_without_sleeping() -> None:
    fake = FakeTime()
    slept: list[float] = []
    pacer = Pacer(STEP_S, 2.0, clock=fake.clock, sleep=slept.append)
    assert _run(pacer, fake, 1000, work_s=0.8e-3) == pytest.approx(0.8)
    assert slept == [] and pacer.lags > 0
    assert pacer.achieved_speed(STEP_S) == pytest.approx(1.25)


def test_a_stall_moves_the_schedule_instead_of_bursting_to_catch_up() -> None:
    fake = FakeTime()
    slept: list[float] = []

    def sleep(duration_s: float) -> None:
        slept.append(duration_s)
        fake.now_s += duration_s

    pacer = Pacer(STEP_S, clock=fake.clock, sleep=sleep)
    fake.now_s += 0.5  # a stall of 500 steps (a page fault, a descheduled process)
    pacer.wait()
    assert pacer.lags == 1 and slept == []
    pacer.wait()
    assert slept == [pytest.approx(STEP_S)]  # the next step keeps its full period
    assert MAX_LAG_S < 0.5


def test_a_pacer_needs_a_positive_step_and_speed() -> None:
    with pytest.raises(ValueError, match="must be positive"):
        Pacer(STEP_S, 0.0)
