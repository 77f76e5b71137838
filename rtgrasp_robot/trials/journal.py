"""The session folder: ``session.json`` (what was run) and ``journal.jsonl`` (what happened).

Each finished or aborted trial appends one JSON line to the journal with a single ``write``,
then flushes and fsyncs, so a crash can at worst leave a partial *last* line, which readers
skip and :meth:`Journal.repair` cuts off before appending again.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from rtgrasp_robot.errors import SessionError

SESSION_FORMAT = "rtgrasp-session/1"
SESSION_FILE = "session.json"
JOURNAL_FILE = "journal.jsonl"
FINISHED = ("success", "failure")


def atomic_write_json(path: Path, data: Any) -> None:
    """Write JSON to ``path`` via a temporary file and a rename, fsynced."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", encoding="utf-8") as handle:
        json.dump(data, handle, indent=2, sort_keys=True)
        handle.write("\n")
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def now_iso() -> str:
    """The current UTC time in ISO 8601."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


@dataclass
class Journal:
    """Append-only trial records of one session."""

    path: Path

    def records(self) -> list[dict[str, Any]]:
        """All complete records, in order (a torn last line is skipped)."""
        if not self.path.exists():
            return []
        out = []
        for line in self.path.read_text(encoding="utf-8").splitlines():
            if not line.strip():
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                break
        return out

    def finished(self) -> dict[str, dict[str, Any]]:
        """The last finished (success or failure) record of each trial, by trial id."""
        return {r["trial"]: r for r in self.records() if r.get("status") in FINISHED}

    def repair(self) -> None:
        """Cut a torn last line left by a crash, so appends start on a fresh line."""
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as handle:
                handle.truncate(keep)
                handle.flush()
                os.fsync(handle.fileno())

    def append(self, record: dict[str, Any]) -> None:
        """Append one record durably (one write, flush, fsync)."""
        line = (json.dumps(record, sort_keys=True) + "\n").encode("utf-8")
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)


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

    def rrd_path(self, trial_id: str) -> Path:
        """Where a trial's log goes."""
        return self.path / f"{trial_id}.rrd"

    @classmethod
    def create(cls, logs_dir: Path, stem: str, meta: dict[str, Any]) -> SessionDir:
        """Make a new, uniquely named session folder and write ``session.json``.

        Raises:
            SessionError: The folder cannot be created.
        """
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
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
            raise SessionError(f"cannot create a session under '{logs_dir}': {err.strerror}") from None
        meta = {"format": SESSION_FORMAT, "name": path.name, "created": now_iso(), **meta}
        atomic_write_json(path / SESSION_FILE, meta)
        return cls(path, meta)

    @classmethod
    def open(cls, path: Path) -> SessionDir:
        """Open an existing session for ``--resume``.

        Raises:
            SessionError: It is not a session folder, or its ``session.json`` is unreadable.
        """
        meta_path = Path(path) / SESSION_FILE
        if not meta_path.is_file():
            raise SessionError(f"'{path}' is not a session folder (no {SESSION_FILE}); pass a folder under logs/ that a run created")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as err:
            raise SessionError(f"cannot read {meta_path}: {err}") from None
        if meta.get("format") != SESSION_FORMAT:
            raise SessionError(f"{meta_path} has format {meta.get('format')!r}; this version resumes {SESSION_FORMAT!r}")
        return cls(Path(path), meta)
