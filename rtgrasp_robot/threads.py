"""How many threads torch's intra-op pool gets: as many as the machine can give this process.

torch starts one thread per core it sees, whether or not other processes keep those cores busy.
On a busy machine its threads then wait on each other at every barrier: on the 2-core development
machine beside one CPU-bound process the shipped ``rt-sim-tiny`` model took several times longer
per prediction with torch's two threads than with one (``BENCHMARKS.md``, "Threads that fit the
machine"). The count is chosen, in this order of precedence:

1. ``--threads N`` on the command line;
2. an explicit ``OMP_NUM_THREADS`` in the environment;
3. the machine: the CPUs this process may run on (``os.sched_getaffinity``), less the share of the
   1-minute load average that falls on them, and at least one.

:func:`apply_threads` sets torch's count at once when torch is loaded, and otherwise through
``OMP_NUM_THREADS`` before torch loads (so a verb that never loads a model never pays for
importing torch); child processes inherit that count, as they share the same CPUs.
"""

from __future__ import annotations

import enum
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass

from rtgrasp_robot.errors import UsageError

OMP_VARIABLE = "OMP_NUM_THREADS"


class ThreadSource(enum.Enum):
    """Where the thread count came from."""

    OPTION = "--threads"
    ENVIRONMENT = OMP_VARIABLE
    MACHINE = "the machine"


@dataclass(frozen=True)
class ThreadChoice:
    """A thread count and where it came from.

    Attributes:
        count: Threads for torch's intra-op pool, at least 1.
        source: What chose it.
    """

    count: int
    source: ThreadSource

    def describe(self) -> str:
        """One line for a log, e.g. ``"1 torch thread (from the machine)"``."""
        return f"{self.count} torch thread{'s' if self.count != 1 else ''} (from {self.source.value})"


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask; the online CPUs where the OS has none)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # macOS and Windows have no affinity call
        return max(1, os.cpu_count() or 1)


def free_cpus(usable: int, load_1min: float, online: int) -> int:
    """The CPUs of this process that the rest of the machine leaves free.

    The load average counts runnable processes over all ``online`` CPUs; the share of it on this
    process's ``usable`` ones is taken as busy (rounded to the nearest CPU).

    Args:
        usable: CPUs this process may run on.
        load_1min: The machine's 1-minute load average.
        online: CPUs online on the machine.

    Returns:
        At least 1, at most ``usable``.
    """
    busy = load_1min * usable / max(online, usable, 1)
    return max(1, min(usable, usable - math.floor(busy + 0.5)))


def choose_threads(requested: int | None, environ: Mapping[str, str] | None = None) -> ThreadChoice:
    """The thread count for this process.

    Args:
        requested: ``--threads`` (``None``: not given).
        environ: The environment to read ``OMP_NUM_THREADS`` from (default: this process's).

    Returns:
        The count, and its source.

    Raises:
        UsageError: ``requested`` below 1, or an ``OMP_NUM_THREADS`` that is not a whole number of at least 1.
    """
    if requested is not None:
        if requested < 1:
            raise UsageError(f"--threads must be at least 1, got {requested}")
        return ThreadChoice(requested, ThreadSource.OPTION)
    text = (os.environ if environ is None else environ).get(OMP_VARIABLE, "").strip()
    if text:
        if not text.isdigit() or int(text) < 1:
            raise UsageError(
                f"{OMP_VARIABLE}={text[:40]!r} is not a thread count; set it to a whole number of at least 1, unset it, or give --threads N"
            )
        return ThreadChoice(int(text), ThreadSource.ENVIRONMENT)
    return ThreadChoice(free_cpus(usable_cpus(), os.getloadavg()[0], os.cpu_count() or 1), ThreadSource.MACHINE)


def apply_threads(requested: int | None) -> ThreadChoice:
    """Give torch's intra-op pool the count :func:`choose_threads` picks.

    Args:
        requested: ``--threads`` (``None``: not given).

    Returns:
        The count applied, and its source.

    Raises:
        UsageError: As :func:`choose_threads`.
    """
    choice = choose_threads(requested)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(choice.count)
    elif choice.source is not ThreadSource.ENVIRONMENT:
        os.environ[OMP_VARIABLE] = str(choice.count)  # read by torch's OpenMP runtime when it loads
    return choice
