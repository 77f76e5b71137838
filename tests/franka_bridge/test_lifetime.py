"""A child that asks for it in its own ``main`` dies with its parent (Linux, real processes)."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys

import pytest

from tests.conftest import guard_s, subprocess_env

pytestmark = pytest.mark.skipif(not hasattr(os, "pidfd_open"), reason="PR_SET_PDEATHSIG and pidfd are Linux's")

DEATH_DEADLINE_S = guard_s(30.0)

CHILD = """
import os, signal, sys
from franka_bridge.lifetime import die_with_parent
die_with_parent(int(sys.argv[1]))
print("armed", flush=True)
signal.pause()
"""

PARENT = """
import os, subprocess, sys
child = subprocess.Popen([sys.executable, "-c", sys.argv[1], str(os.getpid())], stdout=subprocess.PIPE, text=True)
assert child.stdout.readline().strip() == "armed"
print(child.pid, flush=True)
child.wait()
"""


def wait_for_exit(pid: int, timeout_s: float) -> bool:
    """Whether process ``pid`` (not necessarily our child) exits within ``timeout_s`` [s]."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:  # gone already, and reaped by its new parent
        return True
    try:
        readable, _, _ = select.select([fd], [], [], timeout_s)
        return bool(readable)
    finally:
        os.close(fd)


def test_a_child_dies_when_its_parent_is_killed():
    parent = subprocess.Popen([sys.executable, "-c", PARENT, CHILD], stdout=subprocess.PIPE, text=True, env=subprocess_env())
    child_pid = int(parent.stdout.readline())
    try:
        assert not wait_for_exit(child_pid, 0.0), "the child runs while its parent does"
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=DEATH_DEADLINE_S)
        assert wait_for_exit(child_pid, DEATH_DEADLINE_S), "the child died with its parent"
    finally:
        parent.kill()
        parent.wait()
        if not wait_for_exit(child_pid, 0.0):
            os.kill(child_pid, signal.SIGKILL)


def test_a_child_whose_parent_died_before_it_asked_kills_itself():
    not_the_parent = os.getpid() + 1  # its parent is this process
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(not_the_parent)],
        capture_output=True,
        check=False,
        text=True,
        env=subprocess_env(),
        timeout=guard_s(60),
    )
    assert child.returncode == -signal.SIGKILL, child.stderr
    assert child.stdout == ""
