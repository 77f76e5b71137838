"""The bridge runs on the robot PC without the application, torch or transformers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from tests.conftest import guard_s, subprocess_env

PROBE = """
import sys
import franka_bridge.__main__, franka_bridge.server, franka_bridge.backend, franka_bridge.security
heavy = sorted(m for m in ("torch", "transformers", "rtgrasp_robot", "pinocchio", "mujoco") if m in sys.modules)
print("heavy:", heavy)
"""


def test_the_bridge_imports_nothing_heavy():
    out = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, env=subprocess_env(), timeout=guard_s(60), check=True
    )
    assert out.stdout.strip() == "heavy: []", out.stdout + out.stderr


def test_bad_usage_exits_2_with_one_line():
    out = subprocess.run(
        [sys.executable, "-m", "franka_bridge", "--robot-ip", "127.0.0.1", "--state-rate-hz", "10"],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        timeout=guard_s(60),
        check=False,
    )
    assert out.returncode == 2
    assert "--state-rate-hz must be at least 100" in out.stderr


def test_an_unreachable_robot_exits_3_with_the_compatibility_matrix():
    # Nothing listens on the libfranka port of this loopback address.
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "franka_bridge",
            "--robot-ip",
            "127.0.0.254",
            "--bind",
            "tcp://127.0.0.1:0",
            "--state-bind",
            "tcp://127.0.0.1:0",
            "--realtime",
            "ignore",
        ],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        timeout=guard_s(60),
        check=False,
    )
    assert out.returncode == 3, out.stderr
    assert "cannot connect to the robot at 127.0.0.254" in out.stderr
    assert "server version 5" in out.stderr and "server version 10" in out.stderr


def test_a_bridge_started_by_a_parent_that_is_gone_kills_itself_before_anything_else():
    out = subprocess.run(
        [sys.executable, "-m", "franka_bridge", "--robot-ip", "127.0.0.254", "--parent-pid", str(os.getpid() + 1)],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        timeout=guard_s(60),
        check=False,
    )
    assert out.returncode == -signal.SIGKILL, out.stderr
