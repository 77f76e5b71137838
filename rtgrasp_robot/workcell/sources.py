"""Where each value of an effective workcell came from: the built-in defaults, the workcell file, or
the command line (``rtgrasp-robot config show``).

The workcell is loaded by the one path every verb uses (:func:`~rtgrasp_robot.workcell.schema.build_raw`
then :func:`~rtgrasp_robot.workcell.schema.load_workcell`), so what is shown is what a run gets; the
sources are read off the raw data that path merged, never parsed a second time.
"""

from __future__ import annotations

import enum
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtgrasp_robot.config.loader import to_plain
from rtgrasp_robot.workcell.schema import BUILT_IN_SOURCE, WorkcellConfig, build_raw, load_workcell, read_workcell_file


class ValueSource(enum.Enum):
    """Where a value came from."""

    DEFAULT = "default"
    FILE = "file"
    COMMAND_LINE = "command line"


@dataclass(frozen=True)
class SourcedValue:
    """One leaf of the effective workcell.

    Attributes:
        key: Its dotted key, e.g. ``motion.speed_scale``.
        value: The value as plain data (what a workcell file would hold).
        source: Where it came from.
    """

    key: str
    value: Any
    source: ValueSource


@dataclass(frozen=True)
class SourcedWorkcell:
    """The effective workcell and the source of each of its values.

    Attributes:
        config: The validated workcell, as a run would load it.
        values: Its leaves in file order.
        config_path: The workcell file (``None``: the built-in workcell).
    """

    config: WorkcellConfig
    values: tuple[SourcedValue, ...]
    config_path: Path | None


def sourced_workcell(config_path: Path | None, overrides: Sequence[str], backends: Mapping[str, str | None]) -> SourcedWorkcell:
    """Load the workcell as a run does, and mark where each value came from.

    Args:
        config_path: The ``--config`` file, or ``None`` for the built-in simulated workcell.
        overrides: ``KEY=VALUE`` strings from ``--set`` (and the flags that imply some).
        backends: Section to backend name from ``--driver``/``--camera``/``--predictor`` (``None``: not given).

    Returns:
        The workcell with its sources.

    Raises:
        ConfigError: The file or an override is invalid (the same error a run gives).
    """
    from_file = read_workcell_file(config_path) if config_path is not None else {}
    raw = build_raw(config_path, list(overrides), dict(backends), doc=from_file)
    config = load_workcell(raw, str(config_path) if config_path else BUILT_IN_SOURCE)  # the source a run names
    line_keys = [o.partition("=")[0].strip() for o in overrides] + [f"{s}.type" for s, name in backends.items() if name is not None]
    values = tuple(SourcedValue(key, value, _source(key, raw, from_file, line_keys)) for key, value in _leaves(to_plain(config), ""))
    return SourcedWorkcell(config, values, config_path)


def _leaves(plain: Any, prefix: str) -> Iterator[tuple[str, Any]]:
    """``(dotted key, value)`` for every value that is not a section, in order."""
    if isinstance(plain, dict):
        for name, value in plain.items():
            yield from _leaves(value, f"{prefix}.{name}" if prefix else name)
    else:
        yield prefix, plain


def _present(raw: Mapping[str, Any], key: str) -> bool:
    node: Any = raw
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return False
        node = node[part]
    return True


def _source(key: str, raw: Mapping[str, Any], from_file: Mapping[str, Any], line_keys: Sequence[str]) -> ValueSource:
    """The source of ``key``: given on the command line (itself or a section holding it), else in
    the file, else a default. A value the merged data does not hold is a default, even where the
    file had one (``--driver`` choosing another backend drops the file's driver settings)."""
    if not _present(raw, key):
        return ValueSource.DEFAULT
    if any(key == given or key.startswith(f"{given}.") for given in line_keys):
        return ValueSource.COMMAND_LINE
    if _present(from_file, key):
        return ValueSource.FILE
    return ValueSource.DEFAULT
