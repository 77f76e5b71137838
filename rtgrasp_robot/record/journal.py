"""The session folder: ``session.json`` (what was planned) and ``journal.jsonl`` (what happened).

Each finished or aborted trial appends one JSON line to the journal with a single ``write``,
then flushes and fsyncs, so a crash can at worst leave a partial *last* line, which readers
skip and :meth:`Journal.repair` cuts off before appending again. Every line carries a CRC-32
of its record, so a line altered on disk is told apart from a record: a line that is not a
whole, intact record is skipped with its line number, and every record after it still counts.

A line is a :class:`~rtgrasp_robot.record.trial_record.TrialRecord`: it is written from one and
read back as one, and a line whose values do not fit it (intact, but not what ``run`` writes) is
skipped like any other line that is not a record, with its key named.

``session.json`` holds the plan: the object file's hash, the trial ids in the order they run
and the ``--limit`` that chose them. A session folder belongs to one process at a time: a
resume takes :meth:`SessionDir.lock` for as long as it runs.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import zlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rtgrasp_robot.errors import RecordContentError, SessionError, SessionLockedError, SessionStorageError
from rtgrasp_robot.record.outcome import Status
from rtgrasp_robot.record.trial_record import TrialRecord, record_from_mapping, record_to_mapping

SESSION_FORMAT = "rtgrasp-session/2"
MAX_STEM_CHARS = 64
"""The most of the object file's name a session folder's name takes (a file system allows 255 bytes)."""
SESSION_FILE = "session.json"
JOURNAL_FILE = "journal.jsonl"
LOCK_FILE = "session.lock"
STATUSES = tuple(Status)
CHECKSUM_KEY = "crc32"
REQUIRED_TEXT_KEYS = ("trial", "status", "reason")


def atomic_write_json(path: Path, data: Any) -> None:
    """Write JSON to ``path`` via a temporary file and a rename, fsynced.

    Raises:
        SessionStorageError: The folder cannot be written (a full disk, no permission).
    """
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=2, sort_keys=True)
            handle.write("\n")
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as err:
        raise SessionStorageError.of(path.parent, err, str(path)) from None


def now_iso() -> str:
    """The current UTC time in ISO 8601."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def _checksum(record: dict[str, Any]) -> str:
    """CRC-32 of a record's canonical JSON, as 8 hex digits."""
    return f"{zlib.crc32(json.dumps(record, sort_keys=True).encode('utf-8')):08x}"


def encode_record(record: TrialRecord) -> bytes:
    """One journal line: the record with its checksum, newline-terminated.

    Raises:
        TypeError: ``record`` is not a :class:`TrialRecord` (a line is written only from one).
    """
    if not isinstance(record, TrialRecord):
        raise TypeError(f"a journal line is written from a TrialRecord, not a {type(record).__name__}")
    return encode_line(record_to_mapping(record))


def encode_line(body: dict[str, Any]) -> bytes:
    """One journal line of a JSON object (without a ``crc32`` key), with its checksum, newline-terminated."""
    body = {k: v for k, v in body.items() if k != CHECKSUM_KEY}
    return (json.dumps({**body, CHECKSUM_KEY: _checksum(body)}, sort_keys=True) + "\n").encode("utf-8")


def decode_record(raw: bytes) -> TrialRecord:
    """Parse and check one journal line (without its newline).

    Returns:
        The record.

    Raises:
        ValueError: The line is not a whole, intact trial record; the message says why.
        RecordContentError: It is whole and intact, but a value in it is not what ``run``
            writes (a :class:`ValueError` too), naming the key.
    """
    try:
        value = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError("not UTF-8 text") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"not JSON ({err.msg} at column {err.colno})") from None
    if not isinstance(value, dict):
        raise ValueError(f"a JSON {type(value).__name__}, not a trial record")  # noqa: TRY004 - a bad line of the file, which readers catch as ValueError
    check = value.pop(CHECKSUM_KEY, None)
    if check is None:
        raise ValueError(f"no '{CHECKSUM_KEY}' checksum")
    if check != _checksum(value):
        raise ValueError("its checksum does not match: the line was altered after it was written")
    for key in REQUIRED_TEXT_KEYS:
        if not isinstance(value.get(key), str):
            raise ValueError(f"'{key}' is {value.get(key)!r}, not text")  # noqa: TRY004 - a bad line of the file, as above
    if value["status"] not in STATUSES:
        raise ValueError(f"'status' is {value['status']!r}; expected one of {', '.join(STATUSES)}")
    return record_from_mapping(value)


@dataclass(frozen=True)
class SkippedLine:
    """A journal line that holds no usable record.

    Attributes:
        number: 1-based line number.
        problem: Why it was skipped.
        content: Where the line is an intact JSON object whose values are not what ``run``
            writes: which value (the trial and the key); ``None`` for other lines.
    """

    number: int
    problem: str
    content: RecordContentError | None = None

    def __str__(self) -> str:
        return f"line {self.number}: {self.problem}"


@dataclass(frozen=True)
class JournalReadout:
    """What a journal holds.

    Attributes:
        records: Every intact record, in file order.
        skipped: The lines that were not intact records.
    """

    records: list[TrialRecord] = field(default_factory=list)
    skipped: list[SkippedLine] = field(default_factory=list)

    def finished(self) -> dict[str, TrialRecord]:
        """The last finished (success or failure) record of each trial, by trial id."""
        return {r.trial: r for r in self.records if r.finished}

    def last(self) -> dict[str, TrialRecord]:
        """The last record of each trial, finished or not, in the order the journal first names them."""
        return {r.trial: r for r in self.records}


@dataclass
class Journal:
    """Append-only trial records of one session."""

    path: Path

    def read(self) -> JournalReadout:
        """Every intact record, and every line skipped with its reason.

        Raises:
            SessionError: The file exists but cannot be read.
        """
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return JournalReadout()
        except OSError as err:
            raise SessionError(f"cannot read {self.path}: {err.strerror}") from None
        readout = JournalReadout()
        lines = data.split(b"\n")
        for number, raw in enumerate(lines, start=1):
            if not raw.strip():
                continue
            try:
                readout.records.append(decode_record(raw))
            except RecordContentError as err:
                readout.skipped.append(SkippedLine(number, str(err), err))
            except ValueError as err:
                torn = number == len(lines)
                problem = "an unfinished last line (a write cut short by a crash)" if torn else str(err)
                readout.skipped.append(SkippedLine(number, problem))
        return readout

    def records(self) -> list[TrialRecord]:
        """Every intact record, in order (lines that are not are skipped; see :meth:`read`)."""
        return self.read().records

    def finished(self) -> dict[str, TrialRecord]:
        """The last finished (success or failure) record of each trial, by trial id."""
        return self.read().finished()

    def repair(self) -> None:
        """End the file on a line break before appending again: a torn last line left by a
        crash is cut off; an intact record that only lost its line break gets it back.

        Raises:
            SessionStorageError: The file cannot be written.
        """
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return
        except OSError as err:
            raise SessionStorageError.of(self.path.parent, err, str(self.path)) from None
        if not data or data.endswith(b"\n"):
            return
        start = data.rfind(b"\n") + 1
        try:
            decode_record(data[start:])
        except RecordContentError:
            intact = True  # a whole line, its values aside: kept, and skipped by readers as before
        except ValueError:
            intact = False
        else:
            intact = True
        try:
            with open(self.path, "r+b") as handle:
                if intact:
                    handle.seek(0, os.SEEK_END)
                    handle.write(b"\n")
                else:
                    handle.truncate(start)
                handle.flush()
                os.fsync(handle.fileno())
        except OSError as err:
            raise SessionStorageError.of(self.path.parent, err, str(self.path)) from None

    def append(self, record: TrialRecord) -> None:
        """Append one record durably (one write, flush, fsync).

        Raises:
            SessionStorageError: The file cannot be written (a full disk, no permission).
        """
        line = encode_record(record)
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
            try:
                written = os.write(fd, line)
                if written != len(line):
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                os.fsync(fd)
            finally:
                os.close(fd)
        except OSError as err:
            raise SessionStorageError.of(self.path.parent, err, str(self.path)) from None


@dataclass(frozen=True)
class SessionPlan:
    """The trials a session runs, in order.

    Attributes:
        trial_ids: ``<object>-<placement>`` ids, in the order they run.
        limit: The ``--limit`` that chose them (``None``: every trial of the object file).
    """

    trial_ids: tuple[str, ...]
    limit: int | None

    @classmethod
    def choose(cls, all_ids: Sequence[str], limit: int | None) -> SessionPlan:
        """The first ``limit`` trials of the object file (all of them without a limit)."""
        return cls(tuple(all_ids[:limit] if limit is not None else all_ids), limit)

    def extended(self, all_ids: Sequence[str], limit: int, session: Path) -> SessionPlan:
        """The plan that ``--limit`` on a resume asks for: the first ``limit`` trials of the
        object file, which must hold at least the trials already planned.

        Raises:
            SessionError: ``limit`` would shrink the plan.
        """
        if limit < len(self.trial_ids):
            raise SessionError(
                f"the plan of {session} holds {len(self.trial_ids)} trials; --limit on a resume extends it to the first "
                f"N trials of the object file, so give at least {len(self.trial_ids)}, or leave --limit out to finish the plan"
            )
        return SessionPlan.choose(all_ids, limit)

    def to_dict(self) -> dict[str, Any]:
        """As stored in ``session.json``."""
        return {"trials": list(self.trial_ids), "limit": self.limit}


def _plan_from(meta: dict[str, Any], meta_path: Path) -> SessionPlan:
    plan = meta.get("plan")
    if not isinstance(plan, dict):
        raise SessionError(f"{meta_path}: 'plan' is missing or not a mapping; this file is written by 'run' and must not be edited")
    trials, limit = plan.get("trials"), plan.get("limit")
    if not isinstance(trials, list) or not trials or not all(isinstance(t, str) for t in trials) or len(set(trials)) != len(trials):
        raise SessionError(f"{meta_path}: 'plan.trials' must be a non-empty list of distinct trial ids")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise SessionError(f"{meta_path}: 'plan.limit' must be a whole number of at least 1, or null")
    return SessionPlan(tuple(trials), limit)


_REQUIRED_META = {"objects_path": str, "objects_sha256": str, "workcell": dict}


@dataclass
class SessionDir:
    """A session's folder under ``logs/``.

    Attributes:
        path: The folder.
        meta: The contents of ``session.json``.
    """

    path: Path
    meta: dict[str, Any]

    @property
    def name(self) -> str:
        """The folder's name."""
        return self.path.name

    @property
    def journal(self) -> Journal:
        """The session's journal."""
        return Journal(self.path / JOURNAL_FILE)

    @property
    def plan(self) -> SessionPlan:
        """The trials the session runs (from ``session.json``).

        Raises:
            SessionError: ``session.json`` holds no valid plan.
        """
        return _plan_from(self.meta, self.path / SESSION_FILE)

    def save_plan(self, plan: SessionPlan) -> None:
        """Record a new plan in ``session.json`` (atomically).

        Raises:
            SessionStorageError: The folder cannot be written.
        """
        self.meta = {**self.meta, "plan": plan.to_dict()}
        atomic_write_json(self.path / SESSION_FILE, self.meta)

    def discard_unused(self) -> None:
        """Remove a new session's folder when nothing but its own bookkeeping was written to it
        (its devices failed to start), so a failed start leaves no empty session behind."""
        try:
            if {p.name for p in self.path.iterdir()} <= {SESSION_FILE, LOCK_FILE}:
                for name in (SESSION_FILE, LOCK_FILE):
                    (self.path / name).unlink(missing_ok=True)
                self.path.rmdir()
        except OSError:
            pass  # left as it is: the next run makes a new folder anyway

    def rrd_path(self, trial_id: str) -> Path:
        """Where a trial's log goes."""
        return self.path / f"{trial_id}.rrd"

    @contextmanager
    def lock(self) -> Iterator[int | None]:
        """Own the session for the ``with`` block: an exclusive ``flock`` on ``session.lock``,
        which the kernel releases when this process ends, however it ends.

        Yields:
            The PID a previous owner left in the lock file when it died without releasing it
            (its lock was taken over), or ``None``.

        Raises:
            SessionLockedError: A live process holds the session.
            SessionStorageError: The lock file cannot be created.
        """
        path = self.path / LOCK_FILE
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise SessionStorageError.of(self.path, err, str(path)) from None
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SessionLockedError(self.path, _read_pid(fd)) from None
            previous = _read_pid(fd)
            _write_pid(fd, os.getpid())
            try:
                yield previous
            finally:
                _write_pid(fd, None)
        finally:
            os.close(fd)  # releases the lock

    @classmethod
    def create(cls, logs_dir: Path, stem: str, meta: dict[str, Any]) -> SessionDir:
        """Make a new, uniquely named session folder and write ``session.json``.

        Raises:
            SessionError: The folder cannot be created.
        """
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        stem = stem[:MAX_STEM_CHARS]
        try:
            logs_dir.mkdir(parents=True, exist_ok=True)
            for suffix in [""] + [f"-{i}" for i in range(2, 100)]:
                path = logs_dir / f"{stamp}-{stem}{suffix}"
                try:
                    path.mkdir()
                    break
                except FileExistsError:
                    continue
            else:
                raise SessionError(f"could not find a free session name under {logs_dir}")
        except OSError as err:
            raise SessionError(f"cannot create a session under '{logs_dir}': {_folder_problem(logs_dir, err)}") from None
        meta = {"format": SESSION_FORMAT, "name": path.name, "created": now_iso(), **meta}
        try:
            atomic_write_json(path / SESSION_FILE, meta)
        except SessionStorageError as err:
            _remove_empty(path)
            raise SessionError(f"cannot create a session under '{logs_dir}': {err.reason}") from None
        return cls(path, meta)

    @staticmethod
    def check_parent(logs_dir: Path) -> None:
        """Refuse, before anything is built, a ``logs_dir`` that can never hold a session folder:
        a file, a symbolic link loop or a link to nothing (a missing folder is made later).

        Raises:
            SessionError: Naming what ``logs_dir`` is.
        """
        logs_dir = Path(logs_dir)
        if logs_dir.is_symlink() or (logs_dir.exists() and not logs_dir.is_dir()):
            try:
                os.stat(logs_dir)
            except OSError as err:
                raise SessionError(f"cannot create a session under '{logs_dir}': {_folder_problem(logs_dir, err)}") from None
            if not logs_dir.is_dir():
                raise SessionError(f"cannot create a session under '{logs_dir}': it is a file, not a folder; pass another --out")

    @classmethod
    def open(cls, path: Path) -> SessionDir:
        """Open an existing session for ``--resume``.

        Raises:
            SessionError: It is not a session folder, or its ``session.json`` is unreadable or
                not what ``run`` writes.
        """
        meta_path = Path(path) / SESSION_FILE
        if not meta_path.is_file():
            raise SessionError(f"'{path}' is not a session folder (no {SESSION_FILE}); pass a folder under logs/ that a run created")
        try:
            meta = json.loads(meta_path.read_bytes().decode("utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise SessionError(f"cannot read {meta_path}: {err}") from None
        if not isinstance(meta, dict):
            raise SessionError(f"{meta_path} holds a JSON {type(meta).__name__}, not a session's record")
        if meta.get("format") != SESSION_FORMAT:
            raise SessionError(
                f"{meta_path} has format {meta.get('format')!r}; this version resumes {SESSION_FORMAT!r} (sessions that "
                "record their plan): start a new session"
            )
        for key, kind in _REQUIRED_META.items():
            if not isinstance(meta.get(key), kind):
                raise SessionError(
                    f"{meta_path}: '{key}' is missing or not a {kind.__name__}; this file is written by 'run' and must not be edited"
                )
        session = cls(Path(path), meta)
        _plan_from(meta, meta_path)
        return session


def _read_pid(fd: int) -> int | None:
    os.lseek(fd, 0, os.SEEK_SET)
    text = os.read(fd, 64).decode("ascii", errors="replace").strip()
    return int(text) if text.isdigit() else None


def _write_pid(fd: int, pid: int | None) -> None:
    os.ftruncate(fd, 0)
    if pid is not None:
        os.pwrite(fd, f"{pid}\n".encode("ascii"), 0)
    os.fsync(fd)


def _remove_empty(path: Path) -> None:
    """Remove a session folder that holds nothing (or only a failed temporary file)."""
    for child in path.iterdir():
        if not child.name.endswith(".tmp"):
            return
        child.unlink(missing_ok=True)
    path.rmdir()


def _folder_problem(folder: Path, err: OSError) -> str:
    """Why ``folder`` cannot be made or used, in words, with what to do (``err``: the failure)."""
    try:
        os.stat(folder)
    except OSError as stat_err:
        if stat_err.errno == errno.ELOOP:
            return "it is a symbolic link loop; remove the link or pass another --out"
        if folder.is_symlink():
            return f"it is a symbolic link to '{os.readlink(folder)}', which does not exist; fix the link or pass another --out"
    if folder.exists() and not folder.is_dir():
        return "it is a file, not a folder; pass another --out"
    if err.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return f"{err.filename or folder}: {err.strerror}; pass a folder this user can write (--logs DIR)"
    return f"{err.filename or folder}: {err.strerror or err}"
