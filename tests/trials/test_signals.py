"""SIGTERM and SIGHUP arrive as interrupts, once, and only while armed."""

from __future__ import annotations

import os
import signal

import pytest

from rtgrasp_robot.trials.signals import StopSignal, StopSignals, interrupt_name


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_stop_signal_raises_an_interrupt_with_the_shells_exit_code(signum: int, code: int) -> None:
    before = signal.getsignal(signum)
    with pytest.raises(KeyboardInterrupt) as caught, StopSignals():
        os.kill(os.getpid(), signum)
        signal.sigtimedwait([], 0)  # give the interpreter a bytecode boundary to run the handler
    assert isinstance(caught.value, StopSignal)
    assert caught.value.exit_code == code and interrupt_name(caught.value) == signal.Signals(signum).name
    assert signal.getsignal(signum) is before, "the previous handler is back"


def test_only_the_first_signal_raises_and_a_disarmed_one_is_only_noted() -> None:
    with StopSignals() as stops:
        stops.armed = False
        os.kill(os.getpid(), signal.SIGTERM)
        signal.sigtimedwait([], 0)
        assert stops.received is not None and stops.received.name == "SIGTERM"
        stops.armed = True
        os.kill(os.getpid(), signal.SIGHUP)  # the cleanup the first one started is not cut short
        signal.sigtimedwait([], 0)
    assert stops.received.name == "SIGTERM"
    assert interrupt_name(KeyboardInterrupt()) == "Ctrl-C"
