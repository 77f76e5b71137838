"""The physics world's children: how one ended is told with its signal or exit code and its log."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from rtgrasp_robot.errors import SimulatorProcessError
from rtgrasp_robot.sim.physics.processes import ChildProcess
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
