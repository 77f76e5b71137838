"""The journal survives torn writes; sessions are created and reopened."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.errors import SessionError
from rtgrasp_robot.trials.journal import Journal, SessionDir


def test_a_torn_last_line_is_skipped_and_repaired(tmp_path: Path) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    journal.append({"trial": "a-1", "status": "success"})
    journal.append({"trial": "a-2", "status": "aborted"})
    with open(journal.path, "ab") as handle:
        handle.write(b'{"trial": "a-3", "sta')
    assert [r["trial"] for r in journal.records()] == ["a-1", "a-2"]
    assert set(journal.finished()) == {"a-1"}
    journal.repair()
    journal.append({"trial": "a-3", "status": "failure"})
    assert [r["trial"] for r in journal.records()] == ["a-1", "a-2", "a-3"]
    assert all(json.loads(line) for line in journal.path.read_text().splitlines())


def test_sessions_get_unique_folders_and_reopen(tmp_path: Path) -> None:
    first = SessionDir.create(tmp_path, "household", {"objects_sha256": "abc"})
    second = SessionDir.create(tmp_path, "household", {"objects_sha256": "abc"})
    assert first.path != second.path
    reopened = SessionDir.open(first.path)
    assert reopened.meta["objects_sha256"] == "abc"
    with pytest.raises(SessionError, match="not a session folder"):
        SessionDir.open(tmp_path)
