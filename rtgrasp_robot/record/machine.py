"""What a session ran on: the computer and the software versions that decide a learned model's
floats, recorded in ``session.json`` so that a figure can be traced to its machine.

A learned model decodes greedily: another CPU, or another build of torch, gives slightly
different floats, and an answer whose two best tokens are close can flip. Closed-loop figures
then move by a trial or two between machines, so a report says when its sessions ran on different
ones (:func:`differences`).
"""

from __future__ import annotations

import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

MACHINE_KEY = "machine"
"""The key of the record in ``session.json``."""

PACKAGES = ("rtgrasp-robot", "torch", "transformers", "numpy", "mujoco")
"""The distributions whose versions are recorded: the model's arithmetic and the simulated world."""

CPUINFO = Path("/proc/cpuinfo")

NOT_COMPARED = frozenset({"host"})
"""Fields that tell machines apart by name only: the same CPU and software give the same floats."""


def _cpu_model() -> str:
    """The CPU's model name (Linux's ``/proc/cpuinfo``), else what :mod:`platform` says."""
    try:
        for line in CPUINFO.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("model name", "Hardware", "Processor") and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def machine_record() -> dict[str, Any]:
    """This process's machine and software, as plain JSON values.

    Returns:
        ``host``, ``system`` (kernel and release), ``arch``, ``cpu`` (model name), ``logical_cpus``,
        ``python``, ``packages`` (distribution -> version, ``None`` where not installed) and
        ``omp_num_threads`` (the environment variable, ``None`` where unset). Nothing is imported
        to find the versions.
    """
    return {
        "host": platform.node(),
        "system": f"{platform.system()} {platform.release()}".strip(),
        "arch": platform.machine(),
        "cpu": _cpu_model(),
        "logical_cpus": os.cpu_count(),
        "python": platform.python_version(),
        "packages": {name: _version(name) for name in PACKAGES},
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
    }


def describe(record: dict[str, Any]) -> str:
    """One line: the CPU, its threads and the model's software, e.g.
    ``AMD EPYC 7B13, 2 logical CPUs, OMP_NUM_THREADS=1; torch 2.13.0, transformers 5.27.1``."""
    packages = record.get("packages") or {}
    software = ", ".join(f"{name} {version}" for name, version in packages.items() if version and name != "rtgrasp-robot")
    threads = record.get("omp_num_threads")
    head = f"{record.get('cpu', 'unknown CPU')}, {record.get('logical_cpus', '?')} logical CPUs"
    return head + (f", OMP_NUM_THREADS={threads}" if threads else "") + (f"; {software}" if software else "")


def differences(first: dict[str, Any], second: dict[str, Any]) -> list[str]:
    """The fields (``packages.torch``, ``cpu``, ...) in which two records differ, host names aside."""
    changed = []
    for key in sorted((set(first) | set(second)) - NOT_COMPARED):
        a, b = first.get(key), second.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            changed += [f"{key}.{name}" for name in sorted(set(a) | set(b)) if a.get(name) != b.get(name)]
        elif a != b:
            changed.append(key)
    return changed
