"""Where a physics session's time went (benchmarks/physics_time.py), from a session folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.physics_time import main, session_times
from rtgrasp_robot.record.journal import SessionDir, SessionPlan
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord

STARTED = "2026-12-24T10:00:00+00:00"


def _session(logs: Path, pace_line: str | None) -> Path:
    meta = {"objects_path": "household.yaml", "objects_sha256": "0" * 64, "workcell": {}}
    session = SessionDir.create(logs, "household", meta)
    session.meta["created"] = STARTED
    (session.path / "session.json").write_text(json.dumps(session.meta))
    session.save_plan(SessionPlan.choose(["a-1", "a-2", "b-1", "b-2"], None))
    trials = [
        ("a-1", Status.SUCCESS, Reason.LIFTED, {"home": 0.2, "capture": 0.3, "execute": 5.0}, "10:00:08"),
        ("a-2", Status.SUCCESS, Reason.LIFTED, {"home": 0.2, "capture": 0.3, "execute": 4.0}, "10:00:14"),
        ("b-1", Status.SUCCESS, Reason.LIFTED, {"home": 0.2, "capture": 0.3, "execute": 6.0}, "10:00:21"),
        ("b-2", Status.FAILURE, Reason.NO_GRASP, {"home": 0.2, "capture": 0.3}, "10:00:22"),
    ]
    for trial_id, status, reason, durations, at in trials:
        session.journal.append(TrialRecord(trial_id, status, reason, durations_s=durations, finished_at=f"2026-12-24T{at}+00:00"))
    if pace_line is not None:
        (session.path / "simulator.log").write_text(f"some output\n{pace_line}\n")
    return session.path


def test_the_stages_the_rest_and_the_pace(tmp_path) -> None:
    line = "2026-12-24 10:00:23 rtgrasp_robot.sim.physics WARNING stopped after 22.0 s: 0.979 simulated s per s (asked 1.000), 59 stalls over 20 ms"
    times = session_times(_session(tmp_path, line))
    assert (times["trials"], times["lifted"], times["wall_s"], times["per_trial_s"]) == (4, 3, 22.0, 5.5)
    assert times["execute_s"] == pytest.approx(3.75) and times["home_s"] == pytest.approx(0.2)
    assert times["unstaged_s"] == pytest.approx(5.5 - 3.75 - 0.2 - 0.3)
    assert times["lift_execute_s"] == 5.0
    assert times["pace"] == "0.979 (asked 1, 59 stalls)"


def test_a_session_from_before_the_pacer_has_no_pace_and_the_table_has_a_column_each(tmp_path, capsys) -> None:
    old, new = _session(tmp_path / "old", None), _session(tmp_path / "new", "0.990 simulated s per s (asked 2.000), 3 stalls")
    assert main([str(old), str(new), "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "| pace | – | 0.990 (asked 2, 3 stalls) |" in out
    assert "| lifted | 3 | 3 |" in out


def test_a_folder_that_is_not_a_session_exits_2_naming_it(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path)])
    assert stop.value.code == 2
    assert f"{tmp_path} is not a session folder" in capsys.readouterr().err
