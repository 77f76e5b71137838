"""The journal never hides a record; sessions hold their plan and belong to one process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rtgrasp_robot.errors import SessionError, SessionLockedError
from rtgrasp_robot.record.journal import (
    STATUSES,
    Journal,
    SessionDir,
    SessionPlan,
    decode_record,
    encode_line,
    encode_record,
)
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord
from tests.conftest import guard_s, subprocess_env

PLAN = tuple(f"cup-{k}" for k in range(1, 9))
META = {"objects_path": "/x/objects.yaml", "objects_sha256": "abc", "workcell": {}, "plan": SessionPlan(PLAN, None).to_dict()}


def record(trial: str, status: str = "success", **extra) -> TrialRecord:
    return TrialRecord(trial, Status(status), Reason.LIFTED if status == "success" else Reason.MISSED, **extra)


def line_of(trial: str, status: str = "success", **extra) -> dict:
    """A journal line's JSON object, as :func:`record` would be written."""
    return {"trial": trial, "status": status, "reason": "lifted" if status == "success" else "missed", **extra}


def test_a_torn_last_line_is_skipped_and_repaired(tmp_path: Path) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    journal.append(record("a-1"))
    journal.append(record("a-2", "aborted"))
    with open(journal.path, "ab") as handle:
        handle.write(b'{"trial": "a-3", "sta')
    readout = journal.read()
    assert [r.trial for r in readout.records] == ["a-1", "a-2"]
    assert [s.number for s in readout.skipped] == [3] and "unfinished last line" in readout.skipped[0].problem
    assert set(journal.finished()) == {"a-1"}
    journal.repair()
    journal.append(record("a-3", "failure"))
    assert [r.trial for r in journal.records()] == ["a-1", "a-2", "a-3"]
    assert journal.read().skipped == []


def test_an_intact_last_record_that_lost_its_line_break_is_kept(tmp_path: Path) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    journal.append(record("a-1"))
    journal.append(record("a-2"))
    journal.path.write_bytes(journal.path.read_bytes()[:-1])
    assert [r.trial for r in journal.records()] == ["a-1", "a-2"]
    journal.repair()
    journal.append(record("a-3"))
    assert [r.trial for r in journal.records()] == ["a-1", "a-2", "a-3"]


def test_a_corrupt_middle_line_is_skipped_by_number_and_every_later_record_counts(tmp_path: Path) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    for trial in PLAN[:4]:
        journal.append(record(trial))
    lines = journal.path.read_bytes().split(b"\n")
    lines[1] = lines[1].replace(b'"success"', b'"suc\xffess"')
    journal.path.write_bytes(b"\n".join(lines))
    readout = journal.read()
    assert [r.trial for r in readout.records] == ["cup-1", "cup-3", "cup-4"]
    assert [str(s) for s in readout.skipped] == ["line 2: not UTF-8 text"]


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        (b"[1, 2]", "a JSON list, not a trial record"),
        (b'"success"', "a JSON str, not a trial record"),
        (json.dumps(line_of("cup-1")).encode(), "no 'crc32' checksum"),
        (encode_line({"status": "success", "reason": "lifted"}).strip(), "'trial' is None, not text"),
        (encode_line({"trial": "cup-1", "status": "done", "reason": "lifted"}).strip(), "'status' is 'done'"),
        (encode_record(record("cup-1")).strip().replace(b"cup-1", b"cup-7"), "checksum does not match"),
        (b"{not json", "not JSON"),
    ],
)
def test_wrong_shaped_lines_are_reported_not_raised(tmp_path: Path, line: bytes, problem: str) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    journal.path.write_bytes(encode_record(record("cup-2")) + line + b"\n" + encode_record(record("cup-3")))
    readout = journal.read()
    assert [r.trial for r in readout.records] == ["cup-2", "cup-3"]
    (skipped,) = readout.skipped
    assert skipped.number == 2 and problem in skipped.problem


def test_a_record_round_trips_through_its_line() -> None:
    original = record("cup-1", detail="ünïcode, 1e-300 and -0.0", gripper_width_m=0.0, durations_s={"plan": 1e-300, "log": -0.0})
    assert decode_record(encode_record(original).rstrip(b"\n")) == original


def _apply(data: bytes, ops: list[tuple[int, str, bytes]]) -> tuple[bytes, list[tuple[int, int, str]]]:
    """Apply non-overlapping edits at original offsets; returns the result and each edit's span."""
    spans = []
    for offset, kind, payload in sorted(ops, reverse=True):
        if kind == "insert":
            data = data[:offset] + payload + data[offset:]
            spans.append((offset, offset + 1, kind))
        elif kind == "delete":
            data = data[:offset] + data[offset + len(payload) :]
            spans.append((offset, offset + len(payload), kind))
        else:
            data = data[:offset] + payload + data[offset + len(payload) :]
            spans.append((offset, offset + len(payload), kind))
    return data, spans


def _non_overlapping(ops: list[tuple[int, str, bytes]]) -> list[tuple[int, str, bytes]]:
    kept, end = [], -1
    for op in sorted(ops):
        if op[0] > end:
            kept.append(op)
            end = op[0] + len(op[2])
    return kept


@st.composite
def corrupted_journals(draw):
    count = draw(st.integers(1, len(PLAN)))
    records = [
        record(PLAN[k], draw(st.sampled_from(STATUSES)), detail=draw(st.text(max_size=12)), gripper_width_m=draw(st.floats(0.0, 0.08)))
        for k in range(count)
    ]
    lines = [encode_record(r) for r in records]
    data = b"".join(lines)
    op = st.tuples(st.integers(0, len(data) - 1), st.sampled_from(["overwrite", "insert", "delete"]), st.binary(min_size=1, max_size=6))
    ops = _non_overlapping(draw(st.lists(op, min_size=1, max_size=5)))
    return records, lines, ops


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(corrupted_journals())
def test_random_corruption_hides_no_intact_record_and_resume_finishes_the_plan(tmp_path: Path, case) -> None:
    records, lines, ops = case
    data, spans = _apply(b"".join(lines), ops)
    journal = Journal(tmp_path / "journal.jsonl")
    journal.path.write_bytes(data)

    intact, start = [], 0
    for rec, line in zip(records, lines):
        end = start + len(line)  # the line is data[start:end], its line break at end - 1
        touched = any(
            (a < end and b > start) if kind == "insert" else (a < end and b > start - 1)  # the line or the break before it
            for a, b, kind in spans
        )
        if not touched:
            intact.append(rec)
        start = end
    readout = journal.read()
    got = iter(readout.records)
    assert all(any(r == rec for r in got) for rec in intact), "every intact record is read, in order"
    assert all(r in records for r in readout.records), "nothing that was not written reads as a record"
    assert all(1 <= s.number <= data.count(b"\n") + 1 for s in readout.skipped)

    journal.repair()
    done = journal.finished()
    for trial in PLAN:
        if trial not in done:
            journal.append(record(trial))
    assert set(journal.finished()) == set(PLAN), "a resume after the corruption finishes the plan"


def test_sessions_get_unique_folders_and_reopen_with_their_plan(tmp_path: Path) -> None:
    first = SessionDir.create(tmp_path, "household", META)
    second = SessionDir.create(tmp_path, "household", META)
    assert first.path != second.path
    reopened = SessionDir.open(first.path)
    assert reopened.meta["objects_sha256"] == "abc"
    assert reopened.plan == SessionPlan(PLAN, None)
    reopened.save_plan(SessionPlan(PLAN[:2], 2))
    assert SessionDir.open(first.path).plan == SessionPlan(PLAN[:2], 2)
    with pytest.raises(SessionError, match="not a session folder"):
        SessionDir.open(tmp_path)


def test_a_plan_grows_with_limit_and_never_shrinks(tmp_path: Path) -> None:
    plan = SessionPlan.choose(PLAN, 3)
    assert plan.trial_ids == PLAN[:3]
    assert plan.extended(PLAN, 5, tmp_path).trial_ids == PLAN[:5]
    assert plan.extended(PLAN, 100, tmp_path).trial_ids == PLAN
    with pytest.raises(SessionError, match="give at least 3"):
        plan.extended(PLAN, 2, tmp_path)


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"\xff\xfe\x00binary", "cannot read"),
        (b"[1, 2]", "a JSON list"),
        (json.dumps({**META, "format": "rtgrasp-session/1"}).encode(), "this version resumes 'rtgrasp-session/2'"),
        (
            json.dumps({k: v for k, v in {**META, "format": "rtgrasp-session/2"}.items() if k != "workcell"}).encode(),
            "'workcell' is missing",
        ),
        (json.dumps({**META, "format": "rtgrasp-session/2", "plan": {"trials": "cup-1"}}).encode(), "'plan.trials' must be"),
        (json.dumps({**META, "format": "rtgrasp-session/2", "plan": {"trials": ["cup-1"], "limit": 0}}).encode(), "'plan.limit'"),
    ],
)
def test_a_session_file_of_the_wrong_shape_is_a_session_error(tmp_path: Path, content: bytes, words: str) -> None:
    (tmp_path / "session.json").write_bytes(content)
    with pytest.raises(SessionError, match=words.replace("(", r"\(").replace(")", r"\)")):
        SessionDir.open(tmp_path)


def _hold_lock_in_a_child(session: Path) -> subprocess.Popen:
    code = (
        "import sys; from pathlib import Path; from rtgrasp_robot.record.journal import SessionDir\n"
        "lock = SessionDir.open(Path(sys.argv[1])).lock(); lock.__enter__(); print('locked', flush=True); sys.stdin.read()\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(session)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=subprocess_env()
    )
    assert child.stdout.readline().strip() == "locked"
    return child


def test_a_session_is_owned_by_one_process_and_a_dead_owners_lock_is_taken_over(tmp_path: Path) -> None:
    session = SessionDir.create(tmp_path, "household", META)
    holder = _hold_lock_in_a_child(session.path)
    try:
        with pytest.raises(SessionLockedError, match=f"in use by process {holder.pid}"), session.lock():
            pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=guard_s(30))
    with session.lock() as previous:
        assert previous == holder.pid, "the dead owner is named, and its lock is taken over"
        assert (session.path / "session.lock").read_text().strip() == str(os.getpid())
    with session.lock() as previous:
        assert previous is None, "a released lock names no owner"
