"""The physics world's children: how one ended is told with its signal or exit code and its log."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from rtgrasp_robot.errors import SimulatorProcessError
from rtgrasp_robot.sim.physics.processes import ChildProcess, first_ending
from tests.conftest import guard_s


@pytest.mark.parametrize(
    ("code", "ending"),
    [
        ("import os, signal; os.kill(os.getpid(), signal.SIGKILL)", "was killed by SIGKILL"),
        ("raise SystemExit(3)", "exited with code 3"),
    ],
)
def test_a_dead_child_is_described_by_its_signal_or_code_and_its_last_lines(tmp_path: Path, code: str, ending: str) -> None:
    child = ChildProcess(
        "physics simulator", [sys.executable, "-u", "-c", f"print('line one'); print('line two'); {code}"], tmp_path / "simulator.log"
    )
    child.start()
    assert child.process.wait(timeout=guard_s(30)) is not None
    text = child.ending()
    assert text == f"(pid {child.pid}) {ending}; the last lines of simulator.log:\nline one\nline two"
    assert (tmp_path / "simulator.log").read_text() == "line one\nline two\n"
    with pytest.raises(SimulatorProcessError, match=f"the physics simulator {ending} while starting"):
        child.wait_for("never printed", timeout_s=guard_s(30))


def test_a_running_child_has_no_ending(tmp_path: Path) -> None:
    child = ChildProcess("franka bridge", [sys.executable, "-c", "import signal; signal.pause()"], tmp_path / "bridge.log")
    child.start()
    try:
        assert child.ending() is None
    finally:
        child.stop()
    assert child.ending() == f"(pid {child.pid}) was killed by SIGTERM; bridge.log is empty"


def test_the_first_child_to_end_is_waited_for_and_named(tmp_path: Path) -> None:
    flag = tmp_path / "die"
    running = ChildProcess("franka bridge", [sys.executable, "-c", "import signal; signal.pause()"], tmp_path / "bridge.log")
    dying = ChildProcess(
        "physics simulator",
        [
            sys.executable,
            "-u",
            "-c",
            f"import os, time\nprint('ready')\nwhile not os.path.exists({str(flag)!r}): time.sleep(0.01)\nraise SystemExit(3)",
        ],
        tmp_path / "simulator.log",
    )
    running.start(), dying.start()
    try:
        dying.wait_for("ready", timeout_s=guard_s(30))
        assert first_ending([None, running, dying]) is None, "both run: no ending, at once"
        flag.touch()
        assert first_ending([None, running, dying], timeout_s=guard_s(30)) == (
            f"the physics simulator (pid {dying.pid}) exited with code 3; the last lines of simulator.log:\nready"
        ), "the child that ends while it waits is named"
        assert first_ending([running]) is None
    finally:
        running.stop(), dying.stop()
