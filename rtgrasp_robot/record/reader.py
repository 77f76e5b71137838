"""Reading trial logs back with Rerun's own reader, including files cut short by a crash.

An ``.rrd`` stream is a 12-byte file header followed by frames, each a little-endian u64 kind,
a u64 payload length and the payload. A process killed mid-write can leave a partial last
frame, which Rerun's reader refuses; :func:`complete_prefix` finds the end of the last whole
frame so the rest of the file still reads.

A file damaged inside a frame (a flipped bit) can make Rerun's reader panic, which aborts the
whole process. :func:`summarize_isolated` therefore reads in a child process
(``python -m rtgrasp_robot.record.reader FILE``) and reports such a file as corrupt.
"""

from __future__ import annotations

import json
import math
import signal
import struct
import subprocess
import sys
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rtgrasp_robot.errors import TrialLogError
from rtgrasp_robot.record import entities as E

FILE_HEADER_BYTES = 12
FRAME_HEADER = struct.Struct("<QQ")


def complete_prefix(data: bytes) -> int:
    """Length of the longest prefix of an ``.rrd`` stream made of whole frames [bytes]."""
    if len(data) < FILE_HEADER_BYTES or not data.startswith(b"RRF"):
        return 0
    offset = FILE_HEADER_BYTES
    while offset + FRAME_HEADER.size <= len(data):
        _, length = FRAME_HEADER.unpack_from(data, offset)
        end = offset + FRAME_HEADER.size + length
        if end > len(data):
            break
        offset = end
    return offset


@dataclass
class TrialReadout:
    """What a trial log holds.

    Attributes:
        path: The file.
        batches: Entity path (without the leading slash) to the Arrow record batches of the
            chunks logged there; columns are named like ``"TextDocument:text"`` or, for
            ``AnyValues``, by their key.
        truncated: Whether the file ended mid-frame and was read up to its last whole frame.
    """

    path: Path
    batches: dict[str, list[Any]] = field(default_factory=dict)
    truncated: bool = False

    @property
    def entities(self) -> set[str]:
        """Entity paths present."""
        return set(self.batches)

    def columns(self, entity: str) -> set[str]:
        """Column names logged at ``entity``."""
        return {name for batch in self.batches.get(entity, []) for name in batch.schema.names}

    def values(self, entity: str, column: str) -> list[Any]:
        """Every non-null value of ``column`` at ``entity``, as Python objects, in log order."""
        out = []
        for batch in self.batches.get(entity, []):
            if column not in batch.schema.names:
                continue
            array = batch.column(column)
            for i in range(len(array)):
                if array[i].is_valid:
                    out.append(array[i].as_py())
        return out

    def first(self, entity: str, column: str) -> Any:
        """The first value of ``column`` at ``entity``, unwrapped from a 1-element list, or ``None``."""
        found = self.values(entity, column)
        if not found:
            return None
        value = found[0]
        return value[0] if isinstance(value, list) and len(value) == 1 else value

    def rows(self, entity: str, columns: tuple[str, ...]) -> list[dict[str, Any]]:
        """Each row logged at ``entity`` with the ``columns`` it has, unwrapped from 1-element lists, in log order."""
        out = []
        for batch in self.batches.get(entity, []):
            present = [c for c in columns if c in batch.schema.names]
            for i in range(batch.num_rows):
                row = {}
                for name in present:
                    cell = batch.column(name)[i]
                    value = cell.as_py() if cell.is_valid else None
                    value = value[0] if isinstance(value, list) and len(value) == 1 else value
                    if value is not None:
                        row[name] = value
                if row:
                    out.append(row)
        return out

    def count(self, entity: str) -> int:
        """Number of rows at ``entity``."""
        return sum(batch.num_rows for batch in self.batches.get(entity, []))

    def summary(self) -> dict[str, Any]:
        """Object, placement, predictor text and outcome of the trial (``None`` where absent), and
        each attempt's outcome (``run --attempts``; empty for a trial of one attempt)."""
        width = self.first(E.OUTCOME, "gripper_width_m")
        return {
            "trial": self.first(E.INFO, "trial_id"),
            "object": self.first(E.INFO, "object"),
            "category": self.first(E.INFO, "category"),
            "placement": self.first(E.INFO, "placement"),
            "pose": {
                "x_m": self.first(E.INFO, "placement_x_m"),
                "y_m": self.first(E.INFO, "placement_y_m"),
                "yaw_rad": self.first(E.INFO, "placement_yaw_rad"),
            },
            "instruction": self.first(E.INFO, "instruction"),
            "predictor": self.first(E.INFO, "predictor"),
            "text": self.first(E.PREDICTOR_TEXT, "TextDocument:text"),
            "status": self.first(E.OUTCOME, "status"),
            "reason": self.first(E.OUTCOME, "reason"),
            "detail": self.first(E.OUTCOME, "detail"),
            "gripper_width_m": None if width is None or (isinstance(width, float) and math.isnan(width)) else width,
            "target_part": self.first(E.OUTCOME, "target_part"),
            "held_parts": _parts(self.first(E.OUTCOME, "held_parts")),
            "events": [v[0] if isinstance(v, list) else v for v in self.values(E.EVENTS, "TextLog:text")],
            "attempts": [
                {"attempt": row.pop("attempt_number", None)} | row
                for row in self.rows(E.ATTEMPTS, ("attempt_number", "status", "reason", "detail", "feedback"))
            ],
        }


def _parts(joined: Any) -> list[str] | None:
    """The logged ``held_parts`` (comma-joined) as a list; ``None`` where none were logged."""
    if joined is None:
        return None
    return [part for part in str(joined).split(",") if part]


def _read_chunks(path: Path) -> list[Any]:
    from rerun.chunk import RrdReader

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return list(RrdReader(path).stream().collect().stream())


def check_log_path(path: Path) -> None:
    """Refuse a path that is not a file, naming what it is.

    Raises:
        TrialLogError: ``path`` is missing, a directory (a session folder: its logs are named) or
            not a regular file.
    """
    if path.is_dir():
        logs = sorted(p.name for p in path.glob("*.rrd"))
        example = f", e.g. {path / logs[0]}" if logs else ""
        raise TrialLogError(f"'{path}' is a directory; pass one trial log (.rrd) in it{example}")
    if not path.exists():
        raise TrialLogError(f"'{path}' does not exist")
    if not path.is_file():
        raise TrialLogError(f"'{path}' is not a regular file; pass a trial log (.rrd) that 'run' wrote")


def read_trial_log(path: Path) -> TrialReadout:
    """Read a trial's ``.rrd`` with Rerun's reader.

    Args:
        path: The file.

    Returns:
        Its rows by entity.

    Raises:
        TrialLogError: The file is missing or holds no readable Rerun data.
    """
    path = Path(path)
    check_log_path(path)
    readout = TrialReadout(path)
    try:
        chunks = _read_chunks(path)
    except (RuntimeError, ValueError, OSError) as first_error:
        data = path.read_bytes()
        if data == b"" or (complete_prefix(data) == FILE_HEADER_BYTES and data.startswith(b"RRF")):
            # The process stopped before its first flush reached the disk: an empty log.
            readout.truncated = True
            return readout
        end = complete_prefix(data)
        if end <= FILE_HEADER_BYTES:
            raise TrialLogError(f"'{path}' is not a readable Rerun file: {first_error}") from None
        with tempfile.TemporaryDirectory() as tmp:
            prefix = Path(tmp) / path.name
            prefix.write_bytes(data[:end])
            try:
                chunks = _read_chunks(prefix)
            except (RuntimeError, ValueError, OSError) as err:
                raise TrialLogError(f"'{path}' is not a readable Rerun file: {err}") from None
        readout.truncated = True
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        if entity.startswith("__"):
            continue
        readout.batches.setdefault(entity, []).append(chunk.to_record_batch())
    return readout


EXIT_UNREADABLE = 2
CHILD_TIMEOUT_S = 300.0


@dataclass(frozen=True)
class IsolatedReadout:
    """What :func:`summarize_isolated` learnt from a trial log.

    Attributes:
        summary: :meth:`TrialReadout.summary`.
        truncated: Whether the file ended mid-frame.
        entities: How many entity paths hold data (0: nothing was logged).
    """

    summary: dict[str, Any]
    truncated: bool
    entities: int


def _panic_message(stderr: str) -> str:
    """The line after Rust's ``thread '...' panicked at FILE:LINE:``, or ``""``."""
    lines = stderr.splitlines()
    for i, line in enumerate(lines):
        if " panicked at " in line and i + 1 < len(lines):
            return lines[i + 1].strip()[:160]
    return ""


def summarize_isolated(path: Path, timeout_s: float = CHILD_TIMEOUT_S) -> IsolatedReadout:
    """Read a trial log in a child process and return its summary.

    Args:
        path: The ``.rrd`` file.
        timeout_s: Longest the child may take [s].

    Raises:
        TrialLogError: The file is missing, unreadable, or crashes Rerun's reader.
    """
    path = Path(path)
    check_log_path(path)
    command = [sys.executable, "-m", "rtgrasp_robot.record.reader", str(path)]
    try:
        result = subprocess.run(command, capture_output=True, check=False, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise TrialLogError(f"'{path}' could not be read within {timeout_s:.0f} s; is it a trial log?") from None
    if result.returncode == 0:
        doc = json.loads(result.stdout)
        return IsolatedReadout(doc["summary"], doc["truncated"], doc["entities"])
    if result.returncode == EXIT_UNREADABLE and result.stderr.strip():
        raise TrialLogError(result.stderr.strip().splitlines()[-1])
    if result.returncode < 0:
        panic = _panic_message(result.stderr)
        why = f"{signal.Signals(-result.returncode).name}" + (f": {panic}" if panic else "")
        raise TrialLogError(f"'{path}' is corrupt: Rerun's reader crashed on it ({why})")
    raise TrialLogError(f"'{path}' could not be read: the reader exited with code {result.returncode}")


def main(argv: list[str] | None = None) -> int:
    """``python -m rtgrasp_robot.record.reader FILE``: print the trial's summary as JSON."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m rtgrasp_robot.record.reader FILE.rrd", file=sys.stderr)
        return EXIT_UNREADABLE
    try:
        readout = read_trial_log(Path(args[0]))
    except TrialLogError as err:
        print(err, file=sys.stderr)
        return EXIT_UNREADABLE
    except OSError as err:
        print(f"'{args[0]}' cannot be read: {err.strerror or err}", file=sys.stderr)
        return EXIT_UNREADABLE
    print(json.dumps({"summary": readout.summary(), "truncated": readout.truncated, "entities": len(readout.entities)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
