"""Child processes that die with their parent: the physics simulator and the franka bridge.

Each child runs in its own session, so a Ctrl-C in the terminal reaches only the application,
which brakes the arm before it stops the children in order. Each child is told the application's
pid (``--parent-pid``) and asks the kernel, in its own ``main``, to kill it when the application
dies (:func:`franka_bridge.lifetime.die_with_parent`), so a crash leaves no orphan.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time
from collections import deque
from pathlib import Path

from rtgrasp_robot.errors import SimulatorProcessError

TAIL_LINES = 30
DEATH_TAIL_LINES = 5
READER_JOIN_S = 2.0
ENDING_POLL_S = 0.02
"""How often :func:`first_ending` looks at the children again while it waits [s]."""


def how_it_ended(returncode: int) -> str:
    """``"was killed by SIGKILL"`` or ``"exited with code 1"``, from a ``Popen.returncode``."""
    return f"was killed by {signal.Signals(-returncode).name}" if returncode < 0 else f"exited with code {returncode}"


class ChildProcess:
    """One child, its output copied to a log file and kept for error messages.

    Args:
        name: What it is, for messages (``"physics simulator"``).
        argv: Its command line.
        log_path: Where its output goes.
        env: Its environment.
    """

    def __init__(self, name: str, argv: list[str], log_path: Path, env: dict[str, str] | None = None) -> None:
        self.name = name
        self.argv = argv
        self.log_path = log_path
        self.env = env
        self.process: subprocess.Popen | None = None
        self._lines: deque[str] = deque(maxlen=2000)
        self._reader: threading.Thread | None = None

    def start(self) -> None:
        """Start it in its own session (its ``argv`` tells it to die with this process)."""
        self.process = subprocess.Popen(
            self.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            bufsize=1,
            start_new_session=True,
            env=self.env,
        )
        self._reader = threading.Thread(target=self._read, name=f"{self.name} output", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        stdout = self.process.stdout if self.process is not None else None
        if stdout is None:  # started without a pipe: nothing to read
            return
        with open(self.log_path, "a", encoding="utf-8") as log:
            for line in stdout:
                self._lines.append(line)
                log.write(line)
                log.flush()

    @property
    def pid(self) -> int | None:
        """Its process id, once started."""
        return None if self.process is None else self.process.pid

    def tail(self, lines: int = TAIL_LINES) -> str:
        """The last ``lines`` lines it printed."""
        return "".join(list(self._lines)[-lines:])

    def ending(self) -> str | None:
        """How it ended, in words, with its log's last lines; ``None`` while it runs.

        Example: ``(pid 4242) was killed by SIGKILL; the last lines of simulator.log: ...``,
        which follows its name in a message.
        """
        if self.process is None or self.process.poll() is None:
            return None
        if self._reader is not None:
            self._reader.join(timeout=READER_JOIN_S)  # its last lines, up to the end of its output
        last = self.tail(DEATH_TAIL_LINES).strip()
        lines = f"; the last lines of {self.log_path.name}:\n{last}" if last else f"; {self.log_path.name} is empty"
        return f"(pid {self.process.pid}) {how_it_ended(self.process.returncode)}{lines}"

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match:
        """Wait until it prints a line matching ``pattern``.

        Raises:
            SimulatorProcessError: It exited or stayed silent for ``timeout_s`` [s].
        """
        process = self.process
        if process is None:
            raise SimulatorProcessError(self.name, "was never started")
        expression = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        seen = 0
        while time.monotonic() < deadline:
            lines = list(self._lines)
            for line in lines[seen:]:
                match = expression.search(line)
                if match:
                    return match
            seen = len(lines)
            if process.poll() is not None:
                if self._reader is not None:
                    self._reader.join(timeout=READER_JOIN_S)  # its last lines
                raise SimulatorProcessError(self.name, f"{how_it_ended(process.returncode)} while starting:\n{self.tail()}")
            time.sleep(0.05)
        raise SimulatorProcessError(self.name, f"was not ready after {timeout_s:.0f} s:\n{self.tail()}")

    def alive(self) -> bool:
        """Whether it still runs."""
        return self.process is not None and self.process.poll() is None

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGTERM its process group, then SIGKILL after ``timeout_s`` [s]; reap it."""
        if self.process is None:
            return
        for sig, wait_s in ((signal.SIGTERM, timeout_s), (signal.SIGKILL, 5.0)):
            if self.process.poll() is not None:
                break
            try:
                os.killpg(self.process.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.process.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
        try:  # whatever it started in its group (the bridge's gripper process)
            os.killpg(self.process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.process.wait()
        if self._reader is not None:
            self._reader.join(timeout=2.0)


def first_ending(children: list[ChildProcess | None], timeout_s: float = 0.0) -> str | None:
    """The first child seen ended, as ``the <name> (pid N) was killed by ...``, waiting up to
    ``timeout_s`` [s] for one to end; ``None`` while all run (children never started are skipped).

    A child killed with a large address space is reaped only once the kernel has torn it down,
    which can take a while on a loaded machine after its sockets fell silent.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        for child in filter(None, children):
            if (ending := child.ending()) is not None:
                return f"the {child.name} {ending}"
        if time.monotonic() >= deadline:
            return None
        time.sleep(ENDING_POLL_S)
