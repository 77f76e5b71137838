"""Fixtures that run franky-sim and the franka bridge as real subprocesses on 127.0.0.1.

One simulator serves this whole package (it binds the libfranka ports 1337/1338 on its own
loopback address); each module starts its own bridge on ports it binds itself and always kills it.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.conftest import guard_s, subprocess_env

pytest.importorskip("franky_sim", reason="franky-sim is in the sim extra")
pytest.importorskip("pylibfranka", reason="pylibfranka is in the sim extra")

START_TIMEOUT_S = guard_s(60.0)  # a hang guard, scaled to the machine


@dataclass
class Child:
    """A subprocess whose output is collected by a thread.

    Attributes:
        process: The process (its own session, so it can be killed with its children).
        lines: Everything it printed so far.
    """

    process: subprocess.Popen
    lines: list[str] = field(default_factory=list)

    def wait_for_line(self, marker: str, timeout_s: float) -> str:
        """Wait until the child prints ``marker``; returns that line, fails with its output otherwise."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if marker in line:
                    return line
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        self.kill()
        pytest.fail(f"child {self.process.args} did not print {marker!r}:\n" + "".join(self.lines[-40:]))

    @property
    def output(self) -> str:
        """What it printed."""
        return "".join(self.lines)

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Signal the child's whole process group and reap it."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, sig)
            except ProcessLookupError:
                pass
        try:
            self.process.wait(timeout=guard_s(10.0))
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=guard_s(10.0))

    def terminate(self) -> None:
        """SIGTERM, then SIGKILL after 5 s."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        self.kill()


def spawn(args: list[str]) -> Child:
    """Start ``args`` in its own session with merged output."""
    env = subprocess_env()
    env["MUJOCO_GL"] = "egl"
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True)
    child = Child(process)

    def pump() -> None:
        for line in process.stdout:
            child.lines.append(line)

    threading.Thread(target=pump, daemon=True).start()
    return child


def wait_until(condition, timeout_s: float | None = None) -> bool:
    """Poll ``condition()`` until it holds or ``timeout_s`` [s] pass (a hang guard; 30 s scaled to
    the machine by default); returns whether it held."""
    deadline = time.monotonic() + (guard_s(30.0) if timeout_s is None else timeout_s)
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def watch_robot_time(driver, duration_s: float) -> None:
    """Let ``duration_s`` [s] pass on the robot's clock (``time_s`` in its states): a window in
    which something that should not happen would show."""
    until_s = driver.robot_time_s + duration_s
    assert wait_until(lambda: driver.robot_time_s >= until_s), "the robot's clock stopped"


@dataclass(frozen=True)
class Bridge:
    """A running bridge: its endpoints and process."""

    endpoint: str
    state_endpoint: str
    child: Child
    robot_ip: str


def start_bridge(robot_ip: str, *extra: str) -> Bridge:
    """Start ``python -m franka_bridge`` against ``robot_ip`` on loopback ports the system picks
    as the bridge binds (its ready line names them)."""
    args = [sys.executable, "-m", "franka_bridge", "--robot-ip", robot_ip, "--bind", "tcp://127.0.0.1:*", "--realtime", "ignore", *extra]
    child = spawn(args)
    ready = re.search(r"franka-bridge ready on (\S+) state (\S+)", child.wait_for_line("franka-bridge ready", START_TIMEOUT_S))
    return Bridge(ready.group(1), ready.group(2), child, robot_ip)


@pytest.fixture(scope="package")
def franky_sim() -> str:
    """franky-sim (MuJoCo) on a loopback address of its own, for the tests of this package (it
    runs a 1 kHz loop, so it stops before the rest of the suite); yields that address."""
    rng = random.Random(os.getpid())  # seeded, and another address in each concurrent run
    host = f"127.{rng.randint(100, 250)}.{rng.randint(1, 250)}.{rng.randint(1, 250)}"
    child = spawn([sys.executable, "-m", "franky_sim.run_server", "-s", "mujoco", "--hostname", host])
    try:
        child.wait_for_line("Connect to the server", START_TIMEOUT_S)
        yield host
    finally:
        child.kill()
        if os.environ.get("BRIDGE_TEST_SIM_LOG"):
            Path(os.environ["BRIDGE_TEST_SIM_LOG"]).write_text(child.output)


@pytest.fixture(scope="module")
def bridge(franky_sim: str) -> Bridge:
    """A bridge on franky-sim for one test module."""
    running = start_bridge(franky_sim)
    try:
        yield running
    finally:
        running.child.terminate()


def driver_for(bridge: Bridge, **kwargs):
    """A connected :class:`BridgeDriver` for ``bridge``."""
    from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver

    driver = BridgeDriver(bridge.endpoint, state_endpoint=bridge.state_endpoint, **kwargs)
    driver.connect()
    return driver


REST_DRIFT_RAD = 0.002
"""The most any joint may move within :data:`REST_WINDOW_S` of an arm at rest [rad]."""
REST_WINDOW_S = 0.2
"""The robot-clock window over which rest is judged [s]."""


def arm_still(driver) -> bool:
    """Whether no joint moves more than :data:`REST_DRIFT_RAD` within :data:`REST_WINDOW_S` of
    the robot's clock. Rest is judged on positions: franky-sim's measured velocity of joint 7
    carries an offset of several hundredths of a rad/s while the joint stands still."""
    import numpy as np

    before = np.array(driver.state()["q_rad"])
    watch_robot_time(driver, REST_WINDOW_S)
    return float(np.abs(np.array(driver.state()["q_rad"]) - before).max()) < REST_DRIFT_RAD
