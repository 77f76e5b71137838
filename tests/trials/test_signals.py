"""A stop signal is recorded where it lands and raised, once, at the next checkpoint; inside an
``interruptible`` block (a prompt) it raises at once; a pause ends with it."""

from __future__ import annotations

import os
import signal

import pytest

from rtgrasp_robot.stops import StopSignal, StopSignals, checkpoint, interruptible, pause
from rtgrasp_robot.trials.signals import interrupt_name


@pytest.fixture(autouse=True)
def signals_not_ignored():
    """The stop signals as at a terminal: a background job inherits SIGINT ignored, and StopSignals
    leaves an ignored signal ignored."""
    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    yield
    for signum, handler in previous.items():
        signal.signal(signum, handler)


def deliver(signum: int) -> None:
    os.kill(os.getpid(), signum)
    signal.sigtimedwait([], 0)  # give the interpreter a bytecode boundary to run the handler


@pytest.mark.parametrize(
    ("signum", "code", "name"), [(signal.SIGINT, 130, "Ctrl-C"), (signal.SIGTERM, 143, "SIGTERM"), (signal.SIGHUP, 129, "SIGHUP")]
)
def test_a_stop_signal_is_recorded_and_raised_at_the_next_checkpoint_with_the_shells_exit_code(signum: int, code: int, name: str) -> None:
    before = signal.getsignal(signum)
    with StopSignals() as stops:
        deliver(signum)  # the handler itself raises nothing
        assert stops.received is not None and stops.received.signum == signum
        with pytest.raises(StopSignal) as caught:
            checkpoint()
        checkpoint()  # raised once: the cleanup it starts is not cut short
    assert caught.value.exit_code == code and interrupt_name(caught.value) == name
    assert signal.getsignal(signum) is before, "the previous handler is back"


class _Swallowing:
    def __del__(self) -> None:
        deliver(signal.SIGTERM)  # Python discards what a __del__ raises; the request must outlive it


def test_a_signal_that_lands_in_a_del_is_not_lost() -> None:
    with StopSignals() as stops:
        _Swallowing()
        with pytest.raises(StopSignal):
            checkpoint()
    assert stops.received.name == "SIGTERM"


def test_only_the_first_signal_counts() -> None:
    with StopSignals() as stops:
        deliver(signal.SIGTERM)
        deliver(signal.SIGHUP)
        with pytest.raises(StopSignal) as caught:
            checkpoint()
    assert caught.value.name == "SIGTERM" and stops.received is caught.value


def test_a_prompt_ends_at_once() -> None:
    with StopSignals(), pytest.raises(StopSignal) as caught, interruptible():
        deliver(signal.SIGINT)
        raise AssertionError("the handler raises inside an interruptible block")
    assert caught.value.exit_code == 130


def test_a_pause_ends_with_the_request_and_runs_plainly_without_one() -> None:
    with StopSignals():
        deliver(signal.SIGTERM)
        with pytest.raises(StopSignal):
            pause(3600.0)
    pause(0.0)


def test_restore_gives_the_signals_back_and_raises_what_came_first() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with StopSignals() as stops:
        deliver(signal.SIGTERM)
        with pytest.raises(StopSignal):
            stops.restore()
        assert signal.getsignal(signal.SIGTERM) is before


def test_a_signal_ignored_by_who_started_us_stays_ignored() -> None:
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
    try:
        with StopSignals() as stops:
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            deliver(signal.SIGHUP)
            checkpoint()
            assert stops.received is None
    finally:
        signal.signal(signal.SIGHUP, previous)


def test_a_raise_swallowed_inside_a_prompt_is_raised_as_it_ends() -> None:
    with StopSignals() as stops, pytest.raises(StopSignal):
        with interruptible():
            try:
                deliver(signal.SIGTERM)
            except StopSignal:
                pass  # as a __del__ would drop it
        raise AssertionError("the block's end raises what was swallowed")
    assert not stops.armed
